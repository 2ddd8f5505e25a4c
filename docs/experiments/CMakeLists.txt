# The experiment drivers (cmake -DLIPMOTION_BUILD_EXPERIMENTS=ON): one program per study, linked
# against the stages it measures.
add_executable(audiomotion realism_audio/audiomotion.cpp)
target_link_libraries(audiomotion PRIVATE lipmotion_eval lipmotion_dynamics lipmotion_export lipmotion_face
                                          lipmotion_audio lipmotion_media lipmotion_track lipmotion_phonetics
                                          lipmotion_core fmt::fmt Eigen3::Eigen)
