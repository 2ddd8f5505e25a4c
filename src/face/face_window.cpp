#include "face/face_window.hpp"

#include <algorithm>
#include <cmath>

namespace lipmotion::face {

int window_factor(double ratio) { return ratio < 1.5 ? 1 : int(std::lround(ratio)); }

void downscale_region(const ImageView& image, int left, int top, int width, int height, int factor, RgbImage& out) {
  out.width = width / factor;
  out.height = height / factor;
  out.pixels.resize(std::size_t(out.width) * std::size_t(out.height) * 3);
  const int area = factor * factor;
  for (int y = 0; y < out.height; ++y) {
    std::uint8_t* row = out.at(0, y);
    for (int x = 0; x < out.width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < factor; ++dy) {
        const std::uint8_t* p = image.at(left + x * factor, top + y * factor + dy);
        for (int dx = 0; dx < factor; ++dx, p += 3) {
          sum[0] += p[0];
          sum[1] += p[1];
          sum[2] += p[2];
        }
      }
      for (int c = 0; c < 3; ++c) row[3 * x + c] = std::uint8_t((sum[c] + area / 2) / area);
    }
  }
}

void FaceWindow::frame(const ImageView& image, const Points& points, double ratio) {
  factor_ = window_factor(ratio);
  view_ = image;
  to_image_ = {};
  if (factor_ == 1) return;
  const Eigen::RowVector2d low = points.colwise().minCoeff(), high = points.colwise().maxCoeff();
  const double margin = (high - low).maxCoeff() / 2;
  const int left = std::clamp(int(std::floor(low.x() - margin)), 0, image.width - 1);
  const int top = std::clamp(int(std::floor(low.y() - margin)), 0, image.height - 1);
  const int right = std::clamp(int(std::ceil(high.x() + margin)), left, image.width - 1);
  const int bottom = std::clamp(int(std::ceil(high.y() + margin)), top, image.height - 1);
  // At least two pixels each way, for the bilinear reads.
  const int width = std::min(image.width - left, std::max(right - left + 1, 2 * factor_));
  const int height = std::min(image.height - top, std::max(bottom - top + 1, 2 * factor_));
  if (width < 2 * factor_ || height < 2 * factor_) {  // a face at the image's edge, almost gone
    factor_ = 1;
    return;
  }
  downscale_region(image, left, top, width, height, factor_, scaled_);
  view_ = scaled_.view();
  // A window pixel's centre is the centre of its block.
  const double f = factor_;
  to_image_ = {f, 0, left + (f - 1) / 2, top + (f - 1) / 2};
}

}  // namespace lipmotion::face
