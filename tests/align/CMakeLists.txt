lipmotion_test(align_tests
  SOURCES hmm_algorithms_test.cpp acoustic_model_test.cpp trainer_test.cpp
  LIBS lipmotion_align)
