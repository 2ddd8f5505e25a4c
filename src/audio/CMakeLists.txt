add_library(lipmotion_audio STATIC
  feature_csv.cpp
  htk_file.cpp
  mfcc.cpp
  mfcc_options.cpp
  mfcc_task.cpp
  parameter_kind.cpp
  real_fft.cpp
  video_frame_features.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
target_link_libraries(lipmotion_audio PUBLIC lipmotion_core lipmotion_media Eigen3::Eigen PRIVATE PkgConfig::FFTW3F)
