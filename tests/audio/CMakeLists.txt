lipmotion_test(audio_tests
  SOURCES real_fft_test.cpp mfcc_test.cpp mfcc_options_test.cpp htk_file_test.cpp feature_csv_test.cpp sptk_golden_test.cpp video_frame_features_test.cpp
  LIBS lipmotion_audio)
