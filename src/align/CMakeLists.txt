add_library(lipmotion_align STATIC
  acoustic_model.cpp
  align_task.cpp
  aligner.cpp
  aligner_evaluate_task.cpp
  aligner_train_task.cpp
  boundary_corrections.cpp
  boundary_figure.cpp
  boundary_refinement.cpp
  corpus.cpp
  decoder.cpp
  emissions.cpp
  features.cpp
  graph.cpp
  hmm_algorithms.cpp
  listen.cpp
  recognize_task.cpp
  recording_features.cpp
  streaming_features.cpp
  streaming_recognizer.cpp
  task_support.cpp
  trainer.cpp)
target_link_libraries(lipmotion_align PUBLIC lipmotion_audio lipmotion_media lipmotion_phonetics lipmotion_core Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
