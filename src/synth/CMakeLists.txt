# eSpeak NG (libespeak-ng) is used only in this stage: text to speech with timed phonemes, and
# `animate`, which drives the dynamics and face stages with it (and the aligner, for recorded speech).
# Its headers at build time; the library itself is loaded when first needed (espeak_library.hpp).
pkg_check_modules(ESPEAK_NG REQUIRED espeak-ng)
# libsndfile writes the WAV files (`say`, `animate --audio-out`).
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)

add_library(lipmotion_synth STATIC
  animate.cpp
  espeak_library.cpp
  espeak_mnemonic.cpp
  espeak_phones.cpp
  event_aligner.cpp
  face_phones.cpp
  say.cpp
  speech.cpp
  wav_file.cpp)
target_link_libraries(lipmotion_synth PUBLIC lipmotion_phonetics lipmotion_media lipmotion_export lipmotion_align PRIVATE lipmotion_dynamics lipmotion_face lipmotion_track PkgConfig::SNDFILE ${CMAKE_DL_LIBS})
target_include_directories(lipmotion_synth PRIVATE ${ESPEAK_NG_INCLUDE_DIRS})
