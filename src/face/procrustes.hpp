// Similarity transforms between shapes and generalised Procrustes alignment (Cootes et al. 1995,
// Appendix A; Goodall 1991): the shape statistics are taken in a frame where position, size and
// rotation are removed.
#pragma once

#include <vector>

#include "face/landmarks.hpp"

namespace lipmotion::face {

// (x, y) -> (a x - b y + tx, b x + a y + ty): scale sqrt(a² + b²), rotation atan2(b, a).
struct Similarity {
  double a = 1.0;
  double b = 0.0;
  double tx = 0.0;
  double ty = 0.0;

  Points apply(const Points& p) const;
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    return {a * p.x() - b * p.y() + tx, b * p.x() + a * p.y() + ty};
  }
  Similarity inverse() const;
  Similarity then(const Similarity& next) const;  // next ∘ this
  double scale() const;
  double rotation() const;  // radians
  static Similarity from_pose(double scale, double rotation, double tx, double ty);
};

// The least-squares similarity that maps `from` onto `to` (same point count).
Similarity fit_similarity(const Points& from, const Points& to);

struct ProcrustesResult {
  Points mean;                    // centred, unit norm (the sum of squared coordinates is 1)
  std::vector<Points> aligned;    // each shape aligned to the mean and projected into its tangent space
  std::vector<Similarity> poses;  // maps the mean frame to each original shape (the inverse alignment)
};

// Iterates: align every shape to the current mean, re-estimate the mean, fix its size and
// orientation; stops when the mean moves less than `tolerance`.
ProcrustesResult generalised_procrustes(const std::vector<Points>& shapes, int max_iterations = 50,
                                        double tolerance = 1e-10);

// Centres a shape and scales it to unit norm.
Points normalised_shape(const Points& shape);

}  // namespace lipmotion::face
