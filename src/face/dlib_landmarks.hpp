// dlib's frontal face detector (HOG + linear SVM) and its 68-point shape predictor (Kazemi &
// Sullivan 2014, the model in Debian's libdlib-data): the annotator of training frames, the
// tracker's (re)initialisation, and the reference the tracker is measured against.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include "face/image.hpp"
#include "face/landmarks.hpp"

namespace lipmotion::face {

// Where libdlib-data installs the 68-point predictor.
std::filesystem::path default_shape_predictor_path();

struct FaceBox {
  double left = 0, top = 0, right = 0, bottom = 0;
};

class DlibLandmarker {
 public:
  explicit DlibLandmarker(const std::filesystem::path& predictor = default_shape_predictor_path());
  ~DlibLandmarker();
  DlibLandmarker(DlibLandmarker&&) noexcept;
  DlibLandmarker& operator=(DlibLandmarker&&) noexcept;

  // The largest face the detector finds, or nullopt.
  std::optional<FaceBox> detect(const ImageView& image);
  // The 68 iBUG points of the face in `box`.
  Points predict(const ImageView& image, const FaceBox& box);
  // Both: detection, then the predictor in the box found.
  std::optional<Points> detect_and_predict(const ImageView& image);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lipmotion::face
