// dlib's frontal face detector (HOG + linear SVM) and its 68-point shape predictor (Kazemi &
// Sullivan 2014, the model in Debian's libdlib-data): the annotator of training frames, the
// tracker's (re)initialisation, and the reference the tracker is measured against.
//
// The detector's cost grows with the frame's area while the faces it finds need only about 80
// pixels, so large frames (720p, 1080p) are scaled down for it by a whole factor and its box is
// mapped back; the predictor reads only pixels near the box, so only that region is converted to
// grey for it.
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

// The detector sees frames scaled down by the smallest whole factor that brings their longer side
// to at most this many pixels (a face a fifth of a 640-pixel frame is still well above the
// detector's smallest).
inline constexpr int kDefaultDetectSize = 640;

class DlibLandmarker {
 public:
  explicit DlibLandmarker(const std::filesystem::path& predictor = default_shape_predictor_path(),
                          int detect_size = kDefaultDetectSize);
  ~DlibLandmarker();
  DlibLandmarker(DlibLandmarker&&) noexcept;
  DlibLandmarker& operator=(DlibLandmarker&&) noexcept;

  // The largest face the detector finds (in `image`'s pixels), or nullopt.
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
