add_library(lipmotion_eval STATIC
  discriminator.cpp
  evaluation.cpp
  folds.cpp
  interval.cpp
  metrics.cpp
  mouth_opening.cpp
  report.cpp)
# Boost.Math (header-only): the Student t distribution of the intervals and paired tests.
find_package(Boost 1.74 REQUIRED)
target_link_libraries(lipmotion_eval PRIVATE Boost::headers)
target_link_libraries(lipmotion_eval PUBLIC lipmotion_dynamics lipmotion_export lipmotion_track lipmotion_phonetics lipmotion_core Eigen3::Eigen
  nlohmann_json::nlohmann_json)
