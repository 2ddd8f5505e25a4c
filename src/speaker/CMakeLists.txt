# A speaker bundle from a person's recordings: the last stage, driving every stage before it.
add_library(lipmotion_speaker STATIC
  build.cpp
  eye_cache.cpp
  landmark_cache.cpp
  manifest.cpp
  report.cpp
  segments.cpp
  subtitles.cpp
  work_cache.cpp)
target_link_libraries(lipmotion_speaker PUBLIC lipmotion_dynamics lipmotion_core nlohmann_json::nlohmann_json
  PRIVATE lipmotion_export lipmotion_synth lipmotion_eval lipmotion_face lipmotion_align lipmotion_media lipmotion_track lipmotion_phonetics)
target_compile_definitions(lipmotion_speaker PRIVATE LIPMOTION_VERSION="${PROJECT_VERSION}")
