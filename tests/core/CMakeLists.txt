lipmotion_test(core_tests
  SOURCES atomic_file_test.cpp error_test.cpp frame_rate_test.cpp markup_test.cpp parallel_test.cpp progress_test.cpp speaker_locator_test.cpp text_test.cpp
  LIBS lipmotion_core)
