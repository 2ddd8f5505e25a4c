lipmotion_test(dynamics_tests
  SOURCES backoff_test.cpp brand_test.cpp dpds_test.cpp frame_voter_test.cpp live_frames_test.cpp models_test.cpp
          motion_filter_test.cpp residual_process_test.cpp audio_conditioning_test.cpp
  LIBS lipmotion_dynamics)
