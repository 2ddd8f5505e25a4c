#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "core/error.hpp"
#include "face/triangulation.hpp"
#include "face/warp.hpp"

namespace lipmotion::face {
namespace {

// A 40 x 30 rectangle with its centre, one pixel in from the frame's corner.
PiecewiseAffineWarp rectangle_warp() {
  Points reference(5, 2);
  reference << 2, 2, 42, 2, 42, 32, 2, 32, 22, 17;
  return PiecewiseAffineWarp(reference, delaunay_triangulation(reference));
}

Eigen::Vector2d affine(const Eigen::Vector2d& p) {
  return {1.3 * p.x() + 0.2 * p.y() + 5, -0.1 * p.x() + 1.1 * p.y() + 10};
}

Points placed(const Points& reference) {
  Points out(reference.rows(), 2);
  for (Eigen::Index i = 0; i < reference.rows(); ++i) out.row(i) = affine(reference.row(i).transpose()).transpose();
  return out;
}

TEST(Warp, TabulatesEveryPixelOfTheMeshOnce) {
  const PiecewiseAffineWarp warp = rectangle_warp();
  EXPECT_EQ(warp.triangles().size(), 4u);
  EXPECT_EQ(warp.pixel_count(), 41 * 31);
  EXPECT_EQ(warp.pixel_index(0, 0), -1);
  const int k = warp.pixel_index(22, 17);
  ASSERT_GE(k, 0);
  EXPECT_EQ(warp.pixel_x(k), 22);
  EXPECT_NEAR(warp.barycentric(k).sum(), 1.0f, 1e-6f);
}

TEST(Warp, RefusesReferenceMeshesThatAreNotFiniteOrTooLarge) {
  Points reference(3, 2);
  reference << 2, 2, 40, 2, 20, 30;
  const std::vector<Triangle> triangles = {{0, 1, 2}};
  reference(1, 0) = std::nan("");
  EXPECT_THROW(PiecewiseAffineWarp(reference, triangles), Error);
  reference(1, 0) = 1e6;  // would tabulate a frame of a million pixels squared
  EXPECT_THROW(PiecewiseAffineWarp(reference, triangles), Error);
}

TEST(Warp, DrawsNothingForVerticesThatAreNotFinite) {
  const PiecewiseAffineWarp warp = rectangle_warp();
  const std::vector<float> texture(static_cast<std::size_t>(warp.pixel_count()) * 3, 200.f);
  RgbImage target(60, 50);
  PiecewiseAffineWarp::DrawBuffer buffer;
  // Every triangle uses the centre vertex (4): with it not finite, no pixel is drawn.
  for (const double bad : {double(NAN), double(INFINITY)}) {
    Points vertices = placed(warp.reference());
    vertices(4, 0) = bad;
    warp.draw(texture.data(), vertices, target, buffer);
  }
  EXPECT_TRUE(std::all_of(target.pixels.begin(), target.pixels.end(), [](std::uint8_t v) { return v == 0; }));
  // A vertex far off but finite: the triangles are clipped to the target, whose corner the mesh
  // placed by `affine` never reaches.
  for (const double far : {1e300, -1e12}) {
    Points vertices = placed(warp.reference());
    vertices(4, 1) = far;
    warp.draw(texture.data(), vertices, target, buffer);
  }
  EXPECT_EQ(*target.at(0, 49), 0);
}

TEST(Warp, SamplesALinearImageExactly) {
  // Bilinear interpolation reproduces a linear image, so the sampled texture at reference pixel
  // x must be the image's value at the affine image of x.
  RgbImage image(100, 80);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 100; ++x) {
      std::uint8_t* p = image.at(x, y);
      p[0] = std::uint8_t(x + y);
      p[1] = std::uint8_t(2 * x);
      p[2] = std::uint8_t(50 + 2 * y);
    }
  const PiecewiseAffineWarp warp = rectangle_warp();
  std::vector<float> texture(std::size_t(warp.pixel_count()) * 3);
  warp.sample(image.view(), placed(warp.reference()), texture.data());
  for (int k = 0; k < warp.pixel_count(); ++k) {
    const Eigen::Vector2d at = affine({double(warp.pixel_x(k)), double(warp.pixel_y(k))});
    ASSERT_NEAR(texture[3 * k], at.x() + at.y(), 1e-3) << k;
    ASSERT_NEAR(texture[3 * k + 1], 2 * at.x(), 1e-3);
    ASSERT_NEAR(texture[3 * k + 2], 50 + 2 * at.y(), 1e-3);
  }
}

TEST(Warp, DrawsTheTextureWhereTheMeshIs) {
  const PiecewiseAffineWarp warp = rectangle_warp();
  std::vector<float> texture(std::size_t(warp.pixel_count()) * 3);
  for (int k = 0; k < warp.pixel_count(); ++k) {
    texture[3 * k] = float(4 * warp.pixel_x(k));
    texture[3 * k + 1] = float(5 * warp.pixel_y(k));
    texture[3 * k + 2] = 128;
  }
  RgbImage image(100, 80, 7);
  PiecewiseAffineWarp::DrawBuffer buffer;
  const Points vertices = placed(warp.reference());
  warp.draw(texture.data(), vertices, image, buffer);
  EXPECT_EQ(image.at(0, 0)[0], 7);  // outside the mesh: untouched
  int checked = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 100; ++x) {
      // Invert the affine map: reference position of image pixel (x, y).
      Eigen::Matrix2d a;
      a << 1.3, 0.2, -0.1, 1.1;
      const Eigen::Vector2d r = a.inverse() * (Eigen::Vector2d(x, y) - Eigen::Vector2d(5, 10));
      if (r.x() < 3 || r.x() > 41 || r.y() < 3 || r.y() > 31) continue;  // well inside
      ASSERT_NEAR(image.at(x, y)[0], 4 * r.x(), 0.6) << x << "," << y;
      ASSERT_NEAR(image.at(x, y)[1], 5 * r.y(), 0.6);
      ASSERT_EQ(image.at(x, y)[2], 128);
      ++checked;
    }
  EXPECT_GT(checked, 800);
}

}  // namespace
}  // namespace lipmotion::face
