add_library(lipmotion_phonetics STATIC
  alignment_json.cpp
  articulation.cpp
  frame_labels.cpp
  grid_align.cpp
  htk_lab.cpp
  label_io.cpp
  lexicon.cpp
  phone_set.cpp
  tasks.cpp
  text_lines.cpp
  textgrid.cpp)
target_link_libraries(lipmotion_phonetics PUBLIC lipmotion_core Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
