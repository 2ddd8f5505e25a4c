# Animator exports: the face's geometry from its parameters, the speaker's mouth calibration, and
# Rhubarb Lip Sync cues, OVR visemes, ARKit blendshapes and landmarks written from it.
add_library(lipmotion_export STATIC
  animation.cpp
  calibrate.cpp
  exporters.cpp
  exports.cpp
  face_geometry.cpp
  mouth_calibration.cpp
  mouth_geometry.cpp
  mouth_mapping.cpp)
target_link_libraries(lipmotion_export
  PUBLIC lipmotion_face lipmotion_track lipmotion_phonetics lipmotion_core
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
