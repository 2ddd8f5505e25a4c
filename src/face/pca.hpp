// Principal component analysis of row samples: the linear shape, texture and combined models.
#pragma once

#include <Eigen/Core>

namespace lipmotion::face {

struct Pca {
  Eigen::VectorXd mean;       // dim
  Eigen::MatrixXd modes;      // dim x k, orthonormal columns, by decreasing variance
  Eigen::VectorXd variances;  // k, the variance of the samples along each mode
  double total_variance = 0;  // of the samples, before truncation

  Eigen::Index dim() const { return mean.size(); }
  Eigen::Index mode_count() const { return modes.cols(); }
  double retained_fraction() const { return total_variance > 0 ? variances.sum() / total_variance : 1.0; }
  Eigen::VectorXd project(const Eigen::VectorXd& x) const { return modes.transpose() * (x - mean); }
  Eigen::VectorXd reconstruct(const Eigen::VectorXd& b) const { return mean + modes * b; }
};

struct PcaLimits {
  Eigen::Index max_modes = 0;      // 0: no limit
  double variance_fraction = 1.0;  // keep the fewest modes that explain this much
  bool centre = true;              // subtract the sample mean (false: the data are already centred)
};

// `samples` has one sample per row. When there are fewer samples than dimensions, the modes come
// from the samples' Gram matrix (Turk & Pentland's trick), which gives the same modes.
Pca fit_pca(const Eigen::MatrixXd& samples, const PcaLimits& limits);

}  // namespace lipmotion::face
