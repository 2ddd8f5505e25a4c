#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/pca.hpp"
#include "face/procrustes.hpp"
#include "face/triangulation.hpp"

namespace lipmotion::face {
namespace {

Points random_shape(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal(0, 10);
  Points p(n, 2);
  for (int i = 0; i < n; ++i) p.row(i) << normal(rng), normal(rng);
  return p;
}

TEST(Procrustes, RecoversAKnownSimilarity) {
  std::mt19937 rng(1);
  const Points from = random_shape(rng, 10);
  const Similarity truth = Similarity::from_pose(1.7, 0.3, 12, -5);
  const Similarity fitted = fit_similarity(from, truth.apply(from));
  EXPECT_NEAR(fitted.scale(), 1.7, 1e-12);
  EXPECT_NEAR(fitted.rotation(), 0.3, 1e-12);
  EXPECT_NEAR(fitted.tx, 12, 1e-10);
  EXPECT_NEAR(fitted.ty, -5, 1e-10);
  const Points back = fitted.inverse().apply(truth.apply(from));
  EXPECT_LT((back - from).cwiseAbs().maxCoeff(), 1e-10);
  const Similarity twice = truth.then(truth);
  EXPECT_NEAR(twice.scale(), 1.7 * 1.7, 1e-12);
  EXPECT_NEAR(twice.rotation(), 0.6, 1e-12);
}

TEST(Procrustes, AlignsSimilarCopiesOntoOneMean) {
  std::mt19937 rng(2);
  const Points base = random_shape(rng, 8);
  std::vector<Points> shapes;
  for (int k = 0; k < 5; ++k) shapes.push_back(Similarity::from_pose(0.5 + k, 0.2 * k, 3.0 * k, -k).apply(base));
  const ProcrustesResult r = generalised_procrustes(shapes);
  EXPECT_NEAR(r.mean.norm(), 1.0, 1e-12);
  EXPECT_LT(r.mean.colwise().mean().norm(), 1e-12);
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    EXPECT_LT((r.aligned[k] - r.mean).norm(), 1e-9);
    EXPECT_LT((r.poses[k].apply(r.mean) - shapes[k]).norm(), 1e-8);
  }
}

TEST(Pca, FindsKnownDirectionsAndVariances) {
  // Samples a*u + b*v + m with a, b symmetric ±3 and ±1: variances 9*n/(n-1) and 1*n/(n-1).
  Eigen::VectorXd u(3), v(3), m(3);
  u << 1, 1, 0;
  v << 1, -1, 1;
  u.normalize();
  v.normalize();
  m << 5, -2, 7;
  Eigen::MatrixXd samples(4, 3);
  samples.row(0) = (m + 3 * u).transpose();
  samples.row(1) = (m - 3 * u).transpose();
  samples.row(2) = (m + v).transpose();
  samples.row(3) = (m - v).transpose();
  const Pca pca = fit_pca(samples, {});
  ASSERT_EQ(pca.mode_count(), 2);
  EXPECT_LT((pca.mean - m).norm(), 1e-12);
  EXPECT_NEAR(pca.variances(0), 18.0 / 3.0, 1e-10);
  EXPECT_NEAR(pca.variances(1), 2.0 / 3.0, 1e-10);
  EXPECT_NEAR(std::abs(pca.modes.col(0).dot(u)), 1.0, 1e-10);
  EXPECT_NEAR(std::abs(pca.modes.col(1).dot(v)), 1.0, 1e-10);
  EXPECT_NEAR(pca.retained_fraction(), 1.0, 1e-12);
  const Eigen::VectorXd x = samples.row(0).transpose();
  EXPECT_LT((pca.reconstruct(pca.project(x)) - x).norm(), 1e-10);
}

TEST(Pca, GramRouteMatchesCovarianceRoute) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd wide(6, 20);
  for (int i = 0; i < wide.size(); ++i) wide.data()[i] = normal(rng);
  // The same data seen with fewer samples than dimensions and, repeated and padded with its
  // mirror images about the mean (which keep mean and modes), with more samples than dimensions.
  const Eigen::MatrixXd mirrored = (2 * wide.colwise().mean()).replicate(6, 1) - wide;
  Eigen::MatrixXd doubled(24, 20);
  doubled << wide, wide, mirrored, mirrored;
  const Pca few = fit_pca(wide, {});
  const Pca many = fit_pca(doubled, {});
  ASSERT_EQ(few.mode_count(), 5);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(std::abs(few.modes.col(k).dot(many.modes.col(k))), 1.0, 1e-8);
    EXPECT_NEAR(few.variances(k) * 5.0 * 4.0 / 23.0, many.variances(k), 1e-8);
  }
  PcaLimits limits;
  limits.max_modes = 2;
  EXPECT_EQ(fit_pca(wide, limits).mode_count(), 2);
}

TEST(Triangulation, SquareWithCentreGivesFourTriangles) {
  Points p(5, 2);
  p << 0, 0, 10, 0, 10, 10, 0, 10, 5, 5;
  const auto triangles = delaunay_triangulation(p);
  ASSERT_EQ(triangles.size(), 4u);
  for (const auto& t : triangles) {
    EXPECT_TRUE(t[0] == 4 || t[1] == 4 || t[2] == 4);
    EXPECT_GT(signed_double_area(p.row(t[0]).transpose(), p.row(t[1]).transpose(), p.row(t[2]).transpose()), 0);
  }
}

TEST(Triangulation, RandomPointsHaveEmptyCircumcircles) {
  std::mt19937 rng(4);
  const Points p = random_shape(rng, 30);
  const auto triangles = delaunay_triangulation(p);
  double area = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector2d a = p.row(t[0]).transpose(), b = p.row(t[1]).transpose(), c = p.row(t[2]).transpose();
    area += signed_double_area(a, b, c) / 2;
    // Circumcentre and radius.
    const double d = 2 * (a.x() * (b.y() - c.y()) + b.x() * (c.y() - a.y()) + c.x() * (a.y() - b.y()));
    const Eigen::Vector2d centre(
        (a.squaredNorm() * (b.y() - c.y()) + b.squaredNorm() * (c.y() - a.y()) + c.squaredNorm() * (a.y() - b.y())) / d,
        (a.squaredNorm() * (c.x() - b.x()) + b.squaredNorm() * (a.x() - c.x()) + c.squaredNorm() * (b.x() - a.x())) /
            d);
    const double radius = (a - centre).norm();
    for (int i = 0; i < p.rows(); ++i) {
      if (i == t[0] || i == t[1] || i == t[2]) continue;
      EXPECT_GE((p.row(i).transpose() - centre).norm(), radius * (1 - 1e-9));
    }
  }
  EXPECT_GT(area, 0);
  EXPECT_THROW(delaunay_triangulation(Points::Zero(2, 2)), Error);
}

}  // namespace
}  // namespace lipmotion::face
