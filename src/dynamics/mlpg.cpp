#include "dynamics/mlpg.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "core/error.hpp"

namespace lipmotion::dynamics {

TridiagonalTrajectory::TridiagonalTrajectory(const DiagonalTrajectoryModel& m,
                                             std::span<const phonetics::PhoneId> phones)
    : frames_(static_cast<Eigen::Index>(phones.size())), dim_(m.static_mean.cols()) {
  const Eigen::Index d = dim_;
  pivot_.resize(frames_, d);
  eliminated_.resize(frames_, d);
  coupling_.resize(frames_, d);
  for (Eigen::Index t = 0; t < frames_; ++t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    // Row t of the normal equations: the static term, the delta of frame t (t >= 1) and the
    // delta of frame t + 1, which involves y_t with coefficient -1.
    auto diag = pivot_.row(t);
    auto rhs = eliminated_.row(t);
    diag = m.static_precision.row(p);
    rhs = m.static_precision.row(p).cwiseProduct(m.static_mean.row(p));
    if (t > 0) {
      diag += m.delta_precision.row(p);
      rhs += m.delta_precision.row(p).cwiseProduct(m.delta_mean.row(p));
    }
    if (t + 1 < frames_) {
      const phonetics::PhoneId next = phones[static_cast<std::size_t>(t + 1)];
      diag += m.delta_precision.row(next);
      rhs -= m.delta_precision.row(next).cwiseProduct(m.delta_mean.row(next));
      coupling_.row(t) = -m.delta_precision.row(next);
    } else {
      coupling_.row(t).setZero();
    }
    // Forward elimination: D_t = A_tt - E_{t-1}^2 / D_{t-1}, z_t = b_t - E_{t-1} z_{t-1} / D_{t-1}.
    if (t > 0) {
      for (Eigen::Index k = 0; k < d; ++k) {
        const double l = coupling_(t - 1, k) / pivot_(t - 1, k);
        pivot_(t, k) -= l * coupling_(t - 1, k);
        eliminated_(t, k) -= l * eliminated_(t - 1, k);
      }
    }
  }
}

FeatureMatrix TridiagonalTrajectory::solve() const {
  FeatureMatrix y(frames_, dim_);
  for (Eigen::Index t = frames_ - 1; t >= 0; --t) {
    if (t + 1 < frames_)
      y.row(t) = (eliminated_.row(t) - coupling_.row(t).cwiseProduct(y.row(t + 1))).cwiseQuotient(pivot_.row(t));
    else
      y.row(t) = eliminated_.row(t).cwiseQuotient(pivot_.row(t));
  }
  return y;
}

FeatureMatrix TridiagonalTrajectory::sample(std::mt19937_64& rng) const {
  // With precision L D L^T, x = L^{-T} D^{-1/2} z has covariance (L D L^T)^{-1}; L's
  // subdiagonal is E_t / D_t.
  FeatureMatrix x(frames_, dim_);
  Eigen::RowVectorXd z(dim_);
  for (Eigen::Index t = frames_ - 1; t >= 0; --t) {
    standard_normal(rng, z.data(), dim_);
    x.row(t) = z.cwiseQuotient(pivot_.row(t).cwiseSqrt());
    if (t + 1 < frames_) x.row(t) -= coupling_.row(t).cwiseQuotient(pivot_.row(t)).cwiseProduct(x.row(t + 1));
  }
  return solve() + x;
}

BlockTrajectory::BlockTrajectory(const FullTrajectoryModel& m, std::span<const phonetics::PhoneId> phones,
                                 Eigen::Index dim)
    : frames_(static_cast<Eigen::Index>(phones.size())), dim_(dim) {
  const Eigen::Index d = dim;
  diagonal_factor_.resize(static_cast<std::size_t>(frames_));
  below_factor_.resize(static_cast<std::size_t>(frames_));
  eliminated_.resize(static_cast<std::size_t>(frames_));
  // For t >= 2, o_t = [y_t; y_t - y_{t-1}] = J_u y_t + J_v y_{t-1}, J_u = [I; I], J_v = [0; -I]:
  // the term adds J_u' W J_u to block (t, t), J_v' W J_v to (t-1, t-1), J_v' W J_u to (t-1, t),
  // and J_u' W o, J_v' W o to the right-hand sides.
  Eigen::MatrixXd diagonal(d, d), next_diagonal(d, d), coupling(d, d);
  Eigen::VectorXd rhs(d), next_rhs(d);
  const auto blocks = [&](phonetics::PhoneId p, Eigen::MatrixXd& uu, Eigen::MatrixXd& vv, Eigen::MatrixXd& vu,
                          Eigen::VectorXd& ru, Eigen::VectorXd& rv) {
    const Eigen::MatrixXd& w = m.precision[p];
    const auto ss = w.topLeftCorner(d, d), sd = w.topRightCorner(d, d), ds = w.bottomLeftCorner(d, d),
               dd = w.bottomRightCorner(d, d);
    const Eigen::VectorXd wm = w * m.mean[p];
    uu = ss + sd + ds + dd;
    vv = dd;
    vu = -(ds + dd);
    ru = wm.head(d) + wm.tail(d);
    rv = -wm.tail(d);
  };
  Eigen::MatrixXd uu(d, d), vv(d, d), vu(d, d);
  Eigen::VectorXd ru(d), rv(d);
  for (Eigen::Index t = 0; t < frames_; ++t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    if (t == 0) {
      diagonal = m.static_precision[p];
      rhs = m.static_precision[p] * m.mean[p].head(d);
    } else {
      diagonal = next_diagonal;
      rhs = next_rhs;
    }
    if (t + 1 < frames_) {
      blocks(phones[static_cast<std::size_t>(t + 1)], uu, vv, vu, ru, rv);
      diagonal += vv;
      rhs += rv;
      coupling = vu;  // block (t, t+1)
      next_diagonal = uu;
      next_rhs = ru;
    }
    // Block Cholesky: L_tt L_tt' = A_tt - L_{t,t-1} L_{t,t-1}',  L_{t+1,t} = A_{t+1,t} L_tt^{-T}.
    const auto ti = static_cast<std::size_t>(t);
    if (t > 0) {
      diagonal.noalias() -= below_factor_[ti - 1] * below_factor_[ti - 1].transpose();
      rhs.noalias() -= below_factor_[ti - 1] * eliminated_[ti - 1];
    }
    Eigen::LLT<Eigen::MatrixXd> llt(diagonal);
    if (llt.info() != Eigen::Success) throw Error("brand: trajectory system is not positive definite");
    diagonal_factor_[ti] = llt.matrixL();
    eliminated_[ti] = llt.matrixL().solve(rhs);
    if (t + 1 < frames_) below_factor_[ti] = llt.matrixL().solve(coupling).transpose();  // A_{t+1,t} = coupling'
  }
}

FeatureMatrix BlockTrajectory::solve() const {
  FeatureMatrix y(frames_, dim_);
  Eigen::VectorXd next(dim_);
  for (Eigen::Index t = frames_ - 1; t >= 0; --t) {
    const auto ti = static_cast<std::size_t>(t);
    Eigen::VectorXd right = eliminated_[ti];
    if (t + 1 < frames_) right.noalias() -= below_factor_[ti].transpose() * next;
    next = diagonal_factor_[ti].transpose().triangularView<Eigen::Upper>().solve(right);
    y.row(t) = next.transpose();
  }
  return y;
}

FeatureMatrix BlockTrajectory::sample(std::mt19937_64& rng) const {
  FeatureMatrix x(frames_, dim_);
  Eigen::VectorXd next(dim_), z(dim_);
  for (Eigen::Index t = frames_ - 1; t >= 0; --t) {
    const auto ti = static_cast<std::size_t>(t);
    standard_normal(rng, z.data(), dim_);
    if (t + 1 < frames_) z.noalias() -= below_factor_[ti].transpose() * next;
    next = diagonal_factor_[ti].transpose().triangularView<Eigen::Upper>().solve(z);
    x.row(t) = next.transpose();
  }
  return solve() + x;
}

}  // namespace lipmotion::dynamics
