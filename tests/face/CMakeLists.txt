lipmotion_test(face_tests
  SOURCES landmarks_test.cpp geometry_test.cpp warp_test.cpp aam_test.cpp window_test.cpp render_test.cpp head_motion_test.cpp blink_model_test.cpp
  LIBS lipmotion_face)
