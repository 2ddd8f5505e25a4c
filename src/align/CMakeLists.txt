add_library(lipmotion_align STATIC
  acoustic_model.cpp
  aligner.cpp
  corpus.cpp
  emissions.cpp
  graph.cpp
  decoder.cpp
  hmm_algorithms.cpp
  trainer.cpp)
target_link_libraries(lipmotion_align PUBLIC lipmotion_phonetics lipmotion_core Eigen3::Eigen)
