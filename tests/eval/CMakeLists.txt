lipmotion_test(eval_tests
  SOURCES discriminator_test.cpp folds_test.cpp interval_test.cpp metrics_test.cpp mouth_opening_test.cpp report_test.cpp
  LIBS lipmotion_eval)
