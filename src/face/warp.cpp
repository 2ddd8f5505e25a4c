#include "face/warp.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/LU>

#include "core/error.hpp"

namespace lipmotion::face {
namespace {

// The largest reference frame side, in pixels: a bound on the tables a model file can ask for.
constexpr double kMaxReferenceSide = 4096;

}  // namespace

Eigen::Matrix<double, 2, 3> triangle_affine(const Eigen::Vector2d& r0, const Eigen::Vector2d& r1,
                                            const Eigen::Vector2d& r2, const Eigen::Vector2d& d0,
                                            const Eigen::Vector2d& d1, const Eigen::Vector2d& d2) {
  Eigen::Matrix2d r, d;
  r << r1 - r0, r2 - r0;
  d << d1 - d0, d2 - d0;
  Eigen::Matrix<double, 2, 3> m;
  m.leftCols<2>() = d * r.inverse();
  m.col(2) = d0 - m.leftCols<2>() * r0;
  return m;
}

PiecewiseAffineWarp::PiecewiseAffineWarp(Points reference, std::vector<Triangle> triangles)
    : reference_(std::move(reference)), triangles_(std::move(triangles)) {
  if (triangles_.empty()) throw Error("a warp needs at least one triangle");
  if (!reference_.allFinite()) throw Error("the reference mesh has a point that is not a finite number");
  if (reference_.minCoeff() < 1.0) throw Error("the reference mesh must lie at least one pixel inside its frame");
  if (reference_.maxCoeff() > kMaxReferenceSide)
    throw Error(fmt::format("the reference mesh reaches {:.0f} pixels, beyond the largest frame a face model has ({})",
                            reference_.maxCoeff(), kMaxReferenceSide));
  width_ = int(std::ceil(reference_.col(0).maxCoeff())) + 2;
  height_ = int(std::ceil(reference_.col(1).maxCoeff())) + 2;
  index_of_.assign(std::size_t(width_) * height_, -1);
  triangles_of_vertex_.assign(reference_.rows(), {});
  triangle_begin_.push_back(0);
  constexpr double kEdge = 1e-9;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const auto& tri = triangles_[t];
    for (int v : tri) triangles_of_vertex_.at(v).push_back(int(t));
    const Eigen::Vector2d a = reference_.row(tri[0]).transpose(), b = reference_.row(tri[1]).transpose(),
                          c = reference_.row(tri[2]).transpose();
    const double area = signed_double_area(a, b, c);
    if (std::abs(area) < 1e-9) throw Error("the reference mesh has a degenerate triangle");
    const int x0 = int(std::floor(std::min({a.x(), b.x(), c.x()}))),
              x1 = int(std::ceil(std::max({a.x(), b.x(), c.x()})));
    const int y0 = int(std::floor(std::min({a.y(), b.y(), c.y()}))),
              y1 = int(std::ceil(std::max({a.y(), b.y(), c.y()})));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d p(x, y);
        const double wa = signed_double_area(p, b, c) / area, wb = signed_double_area(a, p, c) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < -kEdge || wb < -kEdge || wc < -kEdge) continue;
        int& index = index_of_[std::size_t(y) * width_ + x];
        if (index >= 0) continue;  // on an edge already taken by an earlier triangle
        index = int(pixel_x_.size());
        pixel_x_.push_back(float(x));
        pixel_y_.push_back(float(y));
        barycentric_.emplace_back(float(wa), float(wb), float(wc));
      }
    triangle_begin_.push_back(int(pixel_x_.size()));
  }
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      if (index_of_[std::size_t(y) * width_ + x] >= 0) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width_ || ny >= height_) continue;
          const int inside = index_of_[std::size_t(ny) * width_ + nx];
          if (inside >= 0 && (ring_.empty() || ring_.back().first != y * width_ + x))
            ring_.emplace_back(y * width_ + x, ny * width_ + nx);
        }
    }
}

void PiecewiseAffineWarp::sample(const ImageView& image, const Points& vertices, float* texture) const {
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const auto& tri = triangles_[t];
    const auto m = triangle_affine(reference_.row(tri[0]).transpose(), reference_.row(tri[1]).transpose(),
                                   reference_.row(tri[2]).transpose(), vertices.row(tri[0]).transpose(),
                                   vertices.row(tri[1]).transpose(), vertices.row(tri[2]).transpose());
    const float m00 = float(m(0, 0)), m01 = float(m(0, 1)), m02 = float(m(0, 2));
    const float m10 = float(m(1, 0)), m11 = float(m(1, 1)), m12 = float(m(1, 2));
    for (int k = triangle_begin_[t]; k < triangle_begin_[t + 1]; ++k) {
      const float x = pixel_x_[k], y = pixel_y_[k];
      sample_bilinear(image, m00 * x + m01 * y + m02, m10 * x + m11 * y + m12, texture + 3 * k);
    }
  }
}

void PiecewiseAffineWarp::spread(const float* texture, std::vector<float>& dense) const {
  dense.assign(std::size_t(width_) * height_ * 3, 0.f);
  for (int k = 0; k < pixel_count(); ++k) {
    float* out = dense.data() + (std::size_t(pixel_y_[k]) * width_ + std::size_t(pixel_x_[k])) * 3;
    out[0] = texture[3 * k];
    out[1] = texture[3 * k + 1];
    out[2] = texture[3 * k + 2];
  }
  for (const auto& [outside, inside] : ring_)
    for (int c = 0; c < 3; ++c) dense[std::size_t(outside) * 3 + c] = dense[std::size_t(inside) * 3 + c];
}

void PiecewiseAffineWarp::draw(const float* texture, const Points& vertices, RgbImage& target,
                               DrawBuffer& buffer) const {
  spread(texture, buffer.dense);
  const float* dense = buffer.dense.data();
  const float max_x = float(width_ - 1) - 1e-3f, max_y = float(height_ - 1) - 1e-3f;
  for (const auto& tri : triangles_) {
    const Eigen::Vector2d a = vertices.row(tri[0]).transpose(), b = vertices.row(tri[1]).transpose(),
                          c = vertices.row(tri[2]).transpose();
    const double area = signed_double_area(a, b, c);
    // A collapsed triangle covers no pixel; one with a vertex at infinity or NaN none either.
    if (!(std::abs(area) >= 1e-9) || !std::isfinite(area)) continue;
    // Reference position as an affine function of the image position.
    const auto m = triangle_affine(a, b, c, reference_.row(tri[0]).transpose(), reference_.row(tri[1]).transpose(),
                                   reference_.row(tri[2]).transpose());
    // The bounding box clipped to the target in floating point, before any conversion to int.
    const auto clipped = [](double v, int high) { return int(std::clamp(v, -1.0, double(high) + 1.0)); };
    const int x0 = std::max(0, clipped(std::ceil(std::min({a.x(), b.x(), c.x()})), target.width));
    const int x1 = std::min(target.width - 1, clipped(std::floor(std::max({a.x(), b.x(), c.x()})), target.width));
    const int y0 = std::max(0, clipped(std::ceil(std::min({a.y(), b.y(), c.y()})), target.height));
    const int y1 = std::min(target.height - 1, clipped(std::floor(std::max({a.y(), b.y(), c.y()})), target.height));
    const double sign = area > 0 ? 1.0 : -1.0;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d p(x, y);
        if (sign * signed_double_area(p, b, c) < -1e-9 || sign * signed_double_area(a, p, c) < -1e-9 ||
            sign * signed_double_area(a, b, p) < -1e-9)
          continue;
        float rx = float(m(0, 0) * x + m(0, 1) * y + m(0, 2)), ry = float(m(1, 0) * x + m(1, 1) * y + m(1, 2));
        // fmax/fmin, unlike std::clamp, turn NaN into a bound.
        rx = std::fmin(std::fmax(rx, 0.f), max_x);
        ry = std::fmin(std::fmax(ry, 0.f), max_y);
        const int ix = int(rx), iy = int(ry);
        const float fx = rx - float(ix), fy = ry - float(iy);
        const float* p00 = dense + (std::size_t(iy) * width_ + ix) * 3;
        const float* p01 = p00 + std::size_t(width_) * 3;
        std::uint8_t* out = target.at(x, y);
        for (int ch = 0; ch < 3; ++ch) {
          const float top = p00[ch] + fx * (p00[ch + 3] - p00[ch]);
          const float bottom = p01[ch] + fx * (p01[ch + 3] - p01[ch]);
          out[ch] = to_byte(top + fy * (bottom - top));
        }
      }
  }
}

}  // namespace lipmotion::face
