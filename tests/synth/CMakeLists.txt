lipmotion_test(synth_tests
  SOURCES animate_test.cpp espeak_phones_test.cpp event_aligner_test.cpp face_phones_test.cpp speech_test.cpp wav_file_test.cpp
  LIBS lipmotion_synth lipmotion_media lipmotion_dynamics lipmotion_face)
