add_library(lipmotion_phonetics STATIC
  phone_set.cpp)
target_link_libraries(lipmotion_phonetics PUBLIC lipmotion_core Eigen3::Eigen)
