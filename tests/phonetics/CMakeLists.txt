lipmotion_test(phonetics_tests
  SOURCES articulation_test.cpp frame_labels_test.cpp label_io_test.cpp lexicon_test.cpp phone_set_test.cpp
  LIBS lipmotion_phonetics)
