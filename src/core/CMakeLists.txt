add_library(lipmotion_core STATIC
  atomic_file.cpp
  error.cpp
  frame_rate.cpp
  gnuplot.cpp
  log.cpp
  parallel.cpp
  text.cpp)
target_include_directories(lipmotion_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(lipmotion_core PUBLIC fmt::fmt Threads::Threads Eigen3::Eigen)
