# The face model: landmarks, Procrustes, PCA, triangulation and warps, the AAM's build, fit and
# rendering, and dlib's detector and predictor (dlib is used only here).
pkg_check_modules(DLIB REQUIRED dlib-1)
find_package(ZLIB REQUIRED)

add_library(lipmotion_face STATIC
  aam_build.cpp
  aam_fit.cpp
  aam_model.cpp
  annotate.cpp
  blink_model.cpp
  dlib_landmarks.cpp
  evaluate.cpp
  face_window.cpp
  head_motion.cpp
  json_document.cpp
  image.cpp
  inspect.cpp
  landmarks.cpp
  pca.cpp
  procrustes.cpp
  render.cpp
  tracker.cpp
  triangulation.cpp
  warp.cpp)
target_link_libraries(lipmotion_face
  PUBLIC lipmotion_media lipmotion_track lipmotion_phonetics lipmotion_core Eigen3::Eigen
  PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
# dlib-1.pc lists BLAS, LAPACK and the image libraries as plain file paths, which an imported
# pkg-config target would put before the objects on the link line: link its flags in order.
target_include_directories(lipmotion_face SYSTEM PRIVATE ${DLIB_INCLUDE_DIRS})
# dlib's static archive (libdlib-dev ships it) when there is one: the shared library's relocations
# cost every lipmotion command start-up time (docs/experiments/aligner.md, "Training within the reference
# times (shipped)", start-up).
find_library(DLIB_STATIC_LIBRARY NAMES libdlib.a HINTS ${DLIB_LIBRARY_DIRS})
if(DLIB_STATIC_LIBRARY)
  list(TRANSFORM DLIB_LDFLAGS REPLACE "^-ldlib$" "${DLIB_STATIC_LIBRARY}")
endif()
target_link_libraries(lipmotion_face PRIVATE ${DLIB_LDFLAGS})
