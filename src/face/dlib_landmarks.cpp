#include "face/dlib_landmarks.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/serialize.h>
#include <fmt/format.h>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::face {
namespace {

// A grey image in dlib's generic image interface over a vector that keeps its capacity, so that
// converting a differently sized region each frame does not allocate.
struct GreyImage {
  std::vector<unsigned char> pixels;
  long rows = 0, cols = 0;
};
long num_rows(const GreyImage& image) { return image.rows; }
long num_columns(const GreyImage& image) { return image.cols; }
void set_image_size(GreyImage& image, long rows, long cols) {
  image.rows = rows;
  image.cols = cols;
  image.pixels.resize(std::size_t(rows * cols));
}
[[maybe_unused]] void* image_data(GreyImage& image) { return image.pixels.empty() ? nullptr : image.pixels.data(); }
const void* image_data(const GreyImage& image) { return image.pixels.empty() ? nullptr : image.pixels.data(); }
long width_step(const GreyImage& image) { return image.cols; }

}  // namespace
}  // namespace lipmotion::face

template <>
struct dlib::image_traits<lipmotion::face::GreyImage> {
  typedef unsigned char pixel_type;
};

namespace lipmotion::face {

std::filesystem::path default_shape_predictor_path() { return "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"; }

struct DlibLandmarker::Impl {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
  int detect_size = kDefaultDetectSize;
  GreyImage grey;
};

namespace {

// dlib's detector and predictor read grey levels; converting once is cheaper than letting each
// read colour pixels. The grey image is the region [left, left + width) x [top, top + height)
// scaled down by `factor` (each grey pixel the mean of a factor x factor block).
void to_grey(const ImageView& image, int left, int top, int width, int height, int factor, GreyImage& grey) {
  const int cols = width / factor, rows = height / factor;
  set_image_size(grey, rows, cols);
  const int area = factor * factor;
  for (int y = 0; y < rows; ++y) {
    unsigned char* out = grey.pixels.data() + std::size_t(y) * std::size_t(cols);
    if (factor == 1) {
      const std::uint8_t* row = image.at(left, top + y);
      for (int x = 0; x < cols; ++x)
        out[x] = static_cast<unsigned char>((77 * row[3 * x] + 150 * row[3 * x + 1] + 29 * row[3 * x + 2] + 128) >> 8);
      continue;
    }
    for (int x = 0; x < cols; ++x) {
      int sum = 0;
      for (int dy = 0; dy < factor; ++dy) {
        const std::uint8_t* p = image.at(left + x * factor, top + y * factor + dy);
        for (int dx = 0; dx < factor; ++dx, p += 3) sum += 77 * p[0] + 150 * p[1] + 29 * p[2];
      }
      out[x] = static_cast<unsigned char>((sum / area + 128) >> 8);
    }
  }
}

}  // namespace

DlibLandmarker::DlibLandmarker(const std::filesystem::path& predictor, int detect_size)
    : impl_(std::make_unique<Impl>()) {
  if (detect_size < 80) throw UsageError(fmt::format("--detect-size must be at least 80 pixels, not {}", detect_size));
  impl_->detect_size = detect_size;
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
  const int longer = std::max(image.width, image.height);
  const int factor = (longer + impl_->detect_size - 1) / impl_->detect_size;
  to_grey(image, 0, 0, image.width, image.height, factor, impl_->grey);
  const std::vector<dlib::rectangle> faces = impl_->detector(impl_->grey);
  if (faces.empty()) return std::nullopt;
  const auto largest =
      std::max_element(faces.begin(), faces.end(), [](const auto& a, const auto& b) { return a.area() < b.area(); });
  // Back to the frame's pixels: the box covers the same blocks of pixels it covered scaled down.
  const double f = factor;
  return FaceBox{f * double(largest->left()), f * double(largest->top()), f * double(largest->right()) + f - 1,
                 f * double(largest->bottom()) + f - 1};
}

Points DlibLandmarker::predict(const ImageView& image, const FaceBox& box) {
  // The predictor reads pixels around the shape it refines, which starts as its mean shape in the
  // box: half the box's size around it holds all it reads.
  const double margin_x = (box.right - box.left) / 2, margin_y = (box.bottom - box.top) / 2;
  const int left = std::clamp(int(std::floor(box.left - margin_x)), 0, image.width - 1);
  const int top = std::clamp(int(std::floor(box.top - margin_y)), 0, image.height - 1);
  const int right = std::clamp(int(std::ceil(box.right + margin_x)), left, image.width - 1);
  const int bottom = std::clamp(int(std::ceil(box.bottom + margin_y)), top, image.height - 1);
  to_grey(image, left, top, right - left + 1, bottom - top + 1, 1, impl_->grey);
  const dlib::rectangle rect(long(std::lround(box.left)) - left, long(std::lround(box.top)) - top,
                             long(std::lround(box.right)) - left, long(std::lround(box.bottom)) - top);
  const dlib::full_object_detection shape = impl_->predictor(impl_->grey, rect);
  Points points(kIbugPointCount, 2);
  for (int i = 0; i < kIbugPointCount; ++i) {
    points(i, 0) = double(shape.part(i).x() + left);
    points(i, 1) = double(shape.part(i).y() + top);
  }
  return points;
}

std::optional<Points> DlibLandmarker::detect_and_predict(const ImageView& image) {
  const auto box = detect(image);
  if (!box) return std::nullopt;
  return predict(image, *box);
}

}  // namespace lipmotion::face
