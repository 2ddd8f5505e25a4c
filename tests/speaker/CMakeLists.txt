lipmotion_test(speaker_tests
  SOURCES subtitles_test.cpp work_cache_test.cpp
  LIBS lipmotion_speaker)
