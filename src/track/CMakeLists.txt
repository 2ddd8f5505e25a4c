# Frame-synchronous face tracks (a phone and the face features per frame): the data the tracker
# (face) writes and the dynamical models learn from, and the `labels` command's frame labels.
add_library(lipmotion_track STATIC
  labels_task.cpp
  track_io.cpp)
target_link_libraries(lipmotion_track PUBLIC lipmotion_phonetics lipmotion_core Eigen3::Eigen)
