# The face model: landmarks, Procrustes, PCA, triangulation and warps, the AAM's build, fit and
# rendering, and dlib's detector and predictor (dlib is used only here).
pkg_check_modules(DLIB REQUIRED IMPORTED_TARGET dlib-1)
find_package(ZLIB REQUIRED)

add_library(lipmotion_face STATIC
  aam_build.cpp
  aam_fit.cpp
  aam_model.cpp
  dlib_landmarks.cpp
  image.cpp
  landmarks.cpp
  pca.cpp
  procrustes.cpp
  triangulation.cpp
  warp.cpp)
target_link_libraries(lipmotion_face
  PUBLIC lipmotion_phonetics lipmotion_core Eigen3::Eigen
  PRIVATE PkgConfig::DLIB ZLIB::ZLIB)
