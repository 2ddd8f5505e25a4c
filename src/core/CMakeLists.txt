add_library(lipmotion_core STATIC
  atomic_file.cpp
  error.cpp
  frame_rate.cpp
  gnuplot.cpp
  limits.cpp
  log.cpp
  markup.cpp
  parallel.cpp
  speaker_locator.cpp
  text.cpp)
target_include_directories(lipmotion_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(lipmotion_core PUBLIC fmt::fmt Threads::Threads Eigen3::Eigen)
target_link_libraries(lipmotion_core PRIVATE nlohmann_json::nlohmann_json)
# The source tree's shipped speaker: the last place the model resolver looks (speaker_locator.hpp).
target_compile_definitions(lipmotion_core PRIVATE LIPMOTION_SOURCE_SPEAKER="${PROJECT_SOURCE_DIR}/models/grid_s1")
