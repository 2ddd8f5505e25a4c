#include "face/pca.hpp"

#include <Eigen/Eigenvalues>

#include "core/error.hpp"

namespace lipmotion::face {

Pca fit_pca(const Eigen::MatrixXd& samples, const PcaLimits& limits) {
  const Eigen::Index n = samples.rows(), dim = samples.cols();
  if (n < 2) throw Error("PCA needs at least two samples");
  Pca pca;
  pca.mean = limits.centre ? Eigen::VectorXd(samples.colwise().mean().transpose()) : Eigen::VectorXd::Zero(dim);
  const Eigen::MatrixXd centred = samples.rowwise() - pca.mean.transpose();
  const double denominator = double(n - 1);

  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  if (n < dim) {
    const Eigen::MatrixXd gram = centred * centred.transpose() / denominator;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(gram);
    if (solver.info() != Eigen::Success) throw Error("PCA eigen-decomposition failed");
    values = solver.eigenvalues().reverse();
    vectors = centred.transpose() * solver.eigenvectors().rowwise().reverse();
  } else {
    const Eigen::MatrixXd covariance = centred.transpose() * centred / denominator;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
    if (solver.info() != Eigen::Success) throw Error("PCA eigen-decomposition failed");
    values = solver.eigenvalues().reverse();
    vectors = solver.eigenvectors().rowwise().reverse();
  }
  pca.total_variance = values.cwiseMax(0.0).sum();
  // Modes with (numerically) no variance carry no information and cannot be normalised.
  const double floor = 1e-12 * std::max(pca.total_variance, 1e-300);
  Eigen::Index keep = 0;
  double explained = 0;
  while (keep < values.size() && values(keep) > floor) {
    if (limits.max_modes > 0 && keep >= limits.max_modes) break;
    if (pca.total_variance > 0 && explained >= limits.variance_fraction * pca.total_variance) break;
    explained += values(keep);
    ++keep;
  }
  pca.variances = values.head(keep);
  pca.modes = vectors.leftCols(keep);
  for (Eigen::Index k = 0; k < keep; ++k) pca.modes.col(k).normalize();
  return pca;
}

}  // namespace lipmotion::face
