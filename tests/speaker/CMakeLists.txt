lipmotion_test(speaker_tests
  SOURCES eye_cache_test.cpp landmark_cache_test.cpp subtitles_test.cpp work_cache_test.cpp
  LIBS lipmotion_speaker lipmotion_face)
