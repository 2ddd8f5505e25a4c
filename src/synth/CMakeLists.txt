# eSpeak NG (libespeak-ng) is used only in this stage: text to speech with timed phonemes.
pkg_check_modules(ESPEAK_NG REQUIRED IMPORTED_TARGET espeak-ng)

add_library(lipmotion_synth STATIC
  espeak_phones.cpp
  event_aligner.cpp
  say.cpp
  speech.cpp
  wav_file.cpp)
target_link_libraries(lipmotion_synth PUBLIC lipmotion_phonetics PRIVATE PkgConfig::ESPEAK_NG)
