lipmotion_test(align_tests
  SOURCES boundary_corrections_test.cpp hmm_algorithms_test.cpp acoustic_model_test.cpp trainer_test.cpp
  LIBS lipmotion_align)
