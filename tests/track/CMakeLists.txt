lipmotion_test(track_tests
  SOURCES track_io_test.cpp
  LIBS lipmotion_track)
