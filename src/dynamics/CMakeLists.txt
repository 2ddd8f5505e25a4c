add_library(lipmotion_dynamics STATIC
  arhmm.cpp
  audio_conditioning.cpp
  backoff.cpp
  brand.cpp
  dpds.cpp
  frame_voter.cpp
  hmm.cpp
  linear_chain.cpp
  live_frames.cpp
  mlpg.cpp
  model.cpp
  motion_filter.cpp
  residual_process.cpp
  parameters.cpp
  regression.cpp
  slds.cpp
  tasks.cpp)
target_link_libraries(lipmotion_dynamics PUBLIC lipmotion_track lipmotion_phonetics lipmotion_core Eigen3::Eigen nlohmann_json::nlohmann_json)
