#include "face/dlib_landmarks.hpp"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/serialize.h>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::face {

std::filesystem::path default_shape_predictor_path() {
  return "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
}

struct DlibLandmarker::Impl {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
  dlib::array2d<unsigned char> grey;
};

namespace {

// dlib's detector and predictor read grey levels; converting once is cheaper than letting each
// read colour pixels.
void to_grey(const ImageView& image, dlib::array2d<unsigned char>& grey) {
  grey.set_size(image.height, image.width);
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* row = image.at(0, y);
    unsigned char* out = &grey[y][0];
    for (int x = 0; x < image.width; ++x)
      out[x] = static_cast<unsigned char>((77 * row[3 * x] + 150 * row[3 * x + 1] + 29 * row[3 * x + 2] + 128) >> 8);
  }
}

}  // namespace

DlibLandmarker::DlibLandmarker(const std::filesystem::path& predictor) : impl_(std::make_unique<Impl>()) {
  require_readable_file(predictor);
  try {
    dlib::deserialize(predictor.string()) >> impl_->predictor;
  } catch (const std::exception& e) {
    throw Error(std::string("not a dlib shape predictor (") + e.what() + ")", predictor);
  }
  if (impl_->predictor.num_parts() != kIbugPointCount)
    throw Error("the shape predictor does not give the 68 iBUG points", predictor);
}

DlibLandmarker::~DlibLandmarker() = default;
DlibLandmarker::DlibLandmarker(DlibLandmarker&&) noexcept = default;
DlibLandmarker& DlibLandmarker::operator=(DlibLandmarker&&) noexcept = default;

std::optional<FaceBox> DlibLandmarker::detect(const ImageView& image) {
  to_grey(image, impl_->grey);
  const std::vector<dlib::rectangle> faces = impl_->detector(impl_->grey);
  if (faces.empty()) return std::nullopt;
  const auto largest = std::max_element(faces.begin(), faces.end(),
                                        [](const auto& a, const auto& b) { return a.area() < b.area(); });
  return FaceBox{double(largest->left()), double(largest->top()), double(largest->right()), double(largest->bottom())};
}

Points DlibLandmarker::predict(const ImageView& image, const FaceBox& box) {
  to_grey(image, impl_->grey);
  const dlib::rectangle rect(long(std::lround(box.left)), long(std::lround(box.top)), long(std::lround(box.right)),
                             long(std::lround(box.bottom)));
  const dlib::full_object_detection shape = impl_->predictor(impl_->grey, rect);
  Points points(kIbugPointCount, 2);
  for (int i = 0; i < kIbugPointCount; ++i) {
    points(i, 0) = double(shape.part(i).x());
    points(i, 1) = double(shape.part(i).y());
  }
  return points;
}

std::optional<Points> DlibLandmarker::detect_and_predict(const ImageView& image) {
  const auto box = detect(image);
  if (!box) return std::nullopt;
  return predict(image, *box);
}

}  // namespace lipmotion::face
