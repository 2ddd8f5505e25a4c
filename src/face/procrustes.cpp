#include "face/procrustes.hpp"

#include <cmath>

#include "core/error.hpp"

namespace lipmotion::face {

Points Similarity::apply(const Points& p) const {
  Points out(p.rows(), 2);
  out.col(0) = a * p.col(0).array() - b * p.col(1).array() + tx;
  out.col(1) = b * p.col(0).array() + a * p.col(1).array() + ty;
  return out;
}

Similarity Similarity::inverse() const {
  const double d = a * a + b * b;
  const double ia = a / d, ib = -b / d;
  return {ia, ib, -(ia * tx - ib * ty), -(ib * tx + ia * ty)};
}

Similarity Similarity::then(const Similarity& n) const {
  return {n.a * a - n.b * b, n.b * a + n.a * b, n.a * tx - n.b * ty + n.tx, n.b * tx + n.a * ty + n.ty};
}

double Similarity::scale() const { return std::hypot(a, b); }
double Similarity::rotation() const { return std::atan2(b, a); }

Similarity Similarity::from_pose(double scale, double rotation, double tx, double ty) {
  return {scale * std::cos(rotation), scale * std::sin(rotation), tx, ty};
}

Similarity fit_similarity(const Points& from, const Points& to) {
  if (from.rows() != to.rows() || from.rows() < 2) throw Error("cannot align shapes of different sizes");
  const Eigen::RowVector2d cf = from.colwise().mean(), ct = to.colwise().mean();
  double sxx = 0, sxy = 0, norm = 0;
  for (Eigen::Index i = 0; i < from.rows(); ++i) {
    const double fx = from(i, 0) - cf.x(), fy = from(i, 1) - cf.y();
    const double tx = to(i, 0) - ct.x(), ty = to(i, 1) - ct.y();
    sxx += fx * tx + fy * ty;
    sxy += fx * ty - fy * tx;
    norm += fx * fx + fy * fy;
  }
  if (norm <= 0) throw Error("cannot align a shape whose points all coincide");
  const double a = sxx / norm, b = sxy / norm;
  return {a, b, ct.x() - (a * cf.x() - b * cf.y()), ct.y() - (b * cf.x() + a * cf.y())};
}

Points normalised_shape(const Points& shape) {
  Points out = shape.rowwise() - shape.colwise().mean();
  const double norm = out.norm();
  if (norm <= 0) throw Error("a shape whose points all coincide cannot be normalised");
  return out / norm;
}

ProcrustesResult generalised_procrustes(const std::vector<Points>& shapes, int max_iterations, double tolerance) {
  if (shapes.empty()) throw Error("no shapes to align");
  ProcrustesResult result;
  const Points reference = normalised_shape(shapes.front());
  result.mean = reference;
  result.aligned.resize(shapes.size());
  result.poses.resize(shapes.size());
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    Points sum = Points::Zero(reference.rows(), 2);
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      result.aligned[i] = fit_similarity(shapes[i], result.mean).apply(shapes[i]);
      sum += result.aligned[i];
    }
    // Fix the new mean's size and orientation to the first shape's, or it would drift.
    Points mean = normalised_shape(sum);
    mean = fit_similarity(mean, reference).apply(mean);
    mean = normalised_shape(mean);
    const double moved = (mean - result.mean).norm();
    result.mean = mean;
    if (moved < tolerance) break;
  }
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const Similarity to_mean = fit_similarity(shapes[i], result.mean);
    Points aligned = to_mean.apply(shapes[i]);
    // Tangent-space projection: scale so that (x - mean) is orthogonal to the mean, which keeps
    // the shape variation linear (Cootes & Taylor, "Statistical models of appearance", §4.1).
    aligned /= as_vector(aligned).dot(as_vector(result.mean));
    result.aligned[i] = aligned;
    result.poses[i] = to_mean.inverse();
  }
  return result;
}

}  // namespace lipmotion::face
