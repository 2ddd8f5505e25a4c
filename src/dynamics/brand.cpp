#include "dynamics/brand.hpp"

#include <Eigen/Cholesky>

#include "core/error.hpp"

namespace lipmotion::dynamics {
namespace {

// The diagonal model's stream: forward elimination of the tridiagonal system as phones arrive
// (row t is complete once phone t + 1 is known), keeping only the last lookahead + 2 rows.
class MlpgStream final : public FrameStream {
 public:
  MlpgStream(const DiagonalTrajectoryModel& model, std::size_t lookahead)
      : m_(model),
        lookahead_(lookahead),
        ring_(lookahead + 2),
        d_(model.static_mean.cols()),
        pivot_(static_cast<Eigen::Index>(ring_), d_),
        eliminated_(static_cast<Eigen::Index>(ring_), d_),
        coupling_(static_cast<Eigen::Index>(ring_), d_),
        end_pivot_(d_),
        end_eliminated_(d_),
        solution_(static_cast<Eigen::Index>(ring_), d_),
        ready_(static_cast<Eigen::Index>(ring_), d_) {}

  void push(phonetics::PhoneId phone) override {
    const std::size_t n = arrived_++;
    const Eigen::Index row = slot(n);
    // Row n's own terms: its static term and the delta of frame n (n >= 1).
    pivot_.row(row) = m_.static_precision.row(phone);
    eliminated_.row(row) = m_.static_precision.row(phone).cwiseProduct(m_.static_mean.row(phone));
    if (n > 0) {
      pivot_.row(row) += m_.delta_precision.row(phone);
      eliminated_.row(row) += m_.delta_precision.row(phone).cwiseProduct(m_.delta_mean.row(phone));
      // Row n - 1 gains the delta of frame n and becomes complete: eliminate it.
      const Eigen::Index prev = slot(n - 1);
      pivot_.row(prev) += m_.delta_precision.row(phone);
      eliminated_.row(prev) -= m_.delta_precision.row(phone).cwiseProduct(m_.delta_mean.row(phone));
      coupling_.row(prev) = -m_.delta_precision.row(phone);
      if (n > 1) eliminate(slot(n - 2), prev);
    }
    if (n >= lookahead_ + emitted_) emit_until(emitted_ + 1);
  }

  void finish() override {
    if (arrived_ > emitted_) emit_until(arrived_);
  }

  bool pop(double* out) override {
    if (popped_ == emitted_) return false;
    Eigen::Map<Eigen::RowVectorXd>(out, d_) = ready_.row(slot(popped_));
    ++popped_;
    return true;
  }

  std::size_t latency() const override { return lookahead_; }

 private:
  Eigen::Index slot(std::size_t t) const { return static_cast<Eigen::Index>(t % ring_); }

  void eliminate(Eigen::Index before, Eigen::Index row) {
    for (Eigen::Index k = 0; k < d_; ++k) {
      const double l = coupling_(before, k) / pivot_(before, k);
      pivot_(row, k) -= l * coupling_(before, k);
      eliminated_(row, k) -= l * eliminated_(before, k);
    }
  }

  // Solves the system truncated at the last arrived frame and emits frames up to `end`.
  void emit_until(std::size_t end) {
    const std::size_t last = arrived_ - 1;
    end_pivot_ = pivot_.row(slot(last));
    end_eliminated_ = eliminated_.row(slot(last));
    if (last > 0) {
      const Eigen::Index before = slot(last - 1);
      for (Eigen::Index k = 0; k < d_; ++k) {
        const double l = coupling_(before, k) / pivot_(before, k);
        end_pivot_[k] -= l * coupling_(before, k);
        end_eliminated_[k] -= l * eliminated_(before, k);
      }
    }
    solution_.row(slot(last)) = end_eliminated_.cwiseQuotient(end_pivot_);
    for (std::size_t t = last; t-- > emitted_;) {
      const Eigen::Index r = slot(t);
      solution_.row(r) =
          (eliminated_.row(r) - coupling_.row(r).cwiseProduct(solution_.row(slot(t + 1)))).cwiseQuotient(pivot_.row(r));
    }
    for (; emitted_ < end; ++emitted_) ready_.row(slot(emitted_)) = solution_.row(slot(emitted_));
  }

  const DiagonalTrajectoryModel& m_;
  std::size_t lookahead_, ring_;
  Eigen::Index d_;
  FeatureMatrix pivot_, eliminated_, coupling_;
  Eigen::RowVectorXd end_pivot_, end_eliminated_;
  FeatureMatrix solution_, ready_;
  std::size_t arrived_ = 0, emitted_ = 0, popped_ = 0;
};

}  // namespace

void BrandModel::fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) {
  full_ = options.full_covariance;
  const Eigen::VectorXd floor = variance_floor(tracks, options.variance_floor);
  PhoneMoments statics(dim_), deltas(dim_);
  for (const track::Track& track : tracks) {
    for (Eigen::Index t = 0; t < track.features.rows(); ++t) {
      const phonetics::PhoneId p = track.phones[static_cast<std::size_t>(t)];
      statics.add(p, track.features.row(t));
      if (t > 0) deltas.add(p, track.features.row(t) - track.features.row(t - 1));
    }
  }
  PhoneMatrix static_var, delta_var;
  statics.estimate(parents_, floor, diagonal_.static_mean, static_var);
  // Deltas are differences of two frames: their floor is twice the static one.
  deltas.estimate(parents_, 2.0 * floor, diagonal_.delta_mean, delta_var);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    // A phone seen only on first frames has no delta: a flat one, as uncertain as the data.
    if (deltas.count[parents_[p]] == 0.0)
      delta_var.row(static_cast<Eigen::Index>(p)) = 2.0 * static_var.row(parents_[p]);
  }
  diagonal_.static_precision = static_var.cwiseInverse();
  diagonal_.delta_precision = delta_var.cwiseInverse();
  if (full_) fit_full(tracks, floor);
}

void BrandModel::fit_full(std::span<const track::Track> tracks, const Eigen::VectorXd& floor) {
  const Eigen::Index d = dim_;
  std::vector<Eigen::VectorXd> sum(phonetics::kPhoneCount, Eigen::VectorXd::Zero(2 * d));
  std::vector<Eigen::MatrixXd> outer(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(2 * d, 2 * d));
  std::array<double, phonetics::kPhoneCount> count{};
  Eigen::VectorXd o(2 * d);
  for (const track::Track& track : tracks) {
    for (Eigen::Index t = 1; t < track.features.rows(); ++t) {
      const phonetics::PhoneId p = track.phones[static_cast<std::size_t>(t)];
      o << track.features.row(t).transpose(), (track.features.row(t) - track.features.row(t - 1)).transpose();
      sum[p] += o;
      outer[p].selfadjointView<Eigen::Lower>().rankUpdate(o);
      count[p] += 1.0;
    }
  }
  std::vector<Eigen::VectorXd> mean(phonetics::kPhoneCount);
  std::vector<Eigen::MatrixXd> covariance(phonetics::kPhoneCount);
  Eigen::VectorXd ridge(2 * d);
  ridge << floor, 2.0 * floor;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const phonetics::PhoneId parent = parents_[p];
    const auto row = static_cast<Eigen::Index>(parent);
    if (count[parent] > static_cast<double>(2 * d)) {
      mean[p] = sum[parent] / count[parent];
      covariance[p] = Eigen::MatrixXd(outer[parent].selfadjointView<Eigen::Lower>()) / count[parent] -
                      mean[p] * mean[p].transpose();
      // A floor on the covariance: add the variance floor to the diagonal (keeps it SPD).
      covariance[p].diagonal() += ridge;
    } else {
      // Too few frames for a full covariance: the diagonal model's Gaussian.
      mean[p].resize(2 * d);
      mean[p] << diagonal_.static_mean.row(row).transpose(), diagonal_.delta_mean.row(row).transpose();
      Eigen::VectorXd variance(2 * d);
      variance << diagonal_.static_precision.row(row).cwiseInverse().transpose(),
          diagonal_.delta_precision.row(row).cwiseInverse().transpose();
      covariance[p] = variance.asDiagonal();
    }
  }
  set_full_covariances(std::move(mean), std::move(covariance), {});
}

void BrandModel::set_full_covariances(std::vector<Eigen::VectorXd> mean, std::vector<Eigen::MatrixXd> covariance,
                                      const std::filesystem::path& source) {
  const Eigen::Index d = dim_;
  full_model_ = FullTrajectoryModel{};
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    Eigen::LLT<Eigen::MatrixXd> joint(covariance[p]);
    Eigen::LLT<Eigen::MatrixXd> statics(covariance[p].topLeftCorner(d, d));
    if (joint.info() != Eigen::Success || statics.info() != Eigen::Success)
      throw Error("brand: covariance of phone " +
                      std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p))) +
                      " is not positive definite",
                  source);
    full_model_.precision.push_back(joint.solve(Eigen::MatrixXd::Identity(2 * d, 2 * d)));
    full_model_.static_precision.push_back(statics.solve(Eigen::MatrixXd::Identity(d, d)));
    // log|W| = -log|C| = -2 sum log diag(chol(C)).
    full_model_.log_det_precision.push_back(-2.0 *
                                            sum_of_logs(Eigen::VectorXd(joint.matrixL().toDenseMatrix().diagonal())));
    full_model_.log_det_static_precision.push_back(
        -2.0 * sum_of_logs(Eigen::VectorXd(statics.matrixL().toDenseMatrix().diagonal())));
  }
  full_model_.mean = mean;
  full_mean_ = std::move(mean);
  full_covariance_ = std::move(covariance);
}

double BrandModel::log_likelihood(const track::Track& track) const {
  check_track(track);
  const std::vector<phonetics::PhoneId> phones = resolve(track.phones);
  const Eigen::Index d = dim_;
  double total = 0.0;
  Eigen::VectorXd o(2 * d);
  for (Eigen::Index t = 0; t < track.features.rows(); ++t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    if (!full_) {
      total += log_normal_diagonal(track.features.row(t), diagonal_.static_mean.row(p),
                                   diagonal_.static_precision.row(p).cwiseInverse());
      if (t > 0)
        total += log_normal_diagonal(track.features.row(t) - track.features.row(t - 1), diagonal_.delta_mean.row(p),
                                     diagonal_.delta_precision.row(p).cwiseInverse());
      continue;
    }
    // Full: log N(o; m, C) = -1/2 [(o - m)' W (o - m) - log|W| + n log 2π], with W = C^{-1}.
    if (t == 0) {
      const Eigen::VectorXd e = track.features.row(0).transpose() - full_mean_[p].head(d);
      total += -0.5 * (e.dot(full_model_.static_precision[p] * e) - full_model_.log_det_static_precision[p] +
                       static_cast<double>(d) * kLog2Pi);
    } else {
      o << track.features.row(t).transpose(), (track.features.row(t) - track.features.row(t - 1)).transpose();
      const Eigen::VectorXd e = o - full_mean_[p];
      total += -0.5 * (e.dot(full_model_.precision[p] * e) - full_model_.log_det_precision[p] +
                       static_cast<double>(2 * d) * kLog2Pi);
    }
  }
  return total / static_cast<double>(phones.size());
}

FeatureMatrix BrandModel::mean_trajectory(std::span<const phonetics::PhoneId> phones) const {
  if (phones.empty()) return FeatureMatrix(0, dim_);
  if (full_) return BlockTrajectory(full_model_, phones, dim_).solve();
  return TridiagonalTrajectory(diagonal_, phones).solve();
}

FeatureMatrix BrandModel::draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const {
  if (phones.empty()) return FeatureMatrix(0, dim_);
  if (full_) return BlockTrajectory(full_model_, phones, dim_).sample(rng);
  return TridiagonalTrajectory(diagonal_, phones).sample(rng);
}

std::unique_ptr<FrameStream> BrandModel::make_stream() const {
  if (full_) throw Error("brand: streaming needs the diagonal model (this one has full covariances)");
  return std::make_unique<MlpgStream>(diagonal_, lookahead_);
}

void BrandModel::write_parameters(nlohmann::json& json) const {
  json["covariance"] = full_ ? "full" : "diagonal";
  nlohmann::json phones = nlohmann::json::object();
  write_rows(phones, "static_mean", diagonal_.static_mean, parents_);
  write_rows(phones, "static_variance", PhoneMatrix(diagonal_.static_precision.cwiseInverse()), parents_);
  write_rows(phones, "delta_mean", diagonal_.delta_mean, parents_);
  write_rows(phones, "delta_variance", PhoneMatrix(diagonal_.delta_precision.cwiseInverse()), parents_);
  if (full_) {
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
      if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
      nlohmann::json& entry = phones[std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)))];
      entry["joint_mean"] = vector_to_json(full_mean_[p]);
      entry["joint_covariance"] = matrix_to_json(full_covariance_[p]);
    }
  }
  json["phones"] = phones;
}

void BrandModel::read_parameters(const nlohmann::json& json, const std::filesystem::path& source) {
  full_ = read_choice(json, "covariance", {"diagonal", "full"}, source) == "full";
  const nlohmann::json& phones = require_object(json, "phones", source);
  diagonal_.static_mean = read_rows(phones, "static_mean", dim_, parents_, source);
  diagonal_.static_precision = read_rows(phones, "static_variance", dim_, parents_, source, true).cwiseInverse();
  diagonal_.delta_mean = read_rows(phones, "delta_mean", dim_, parents_, source);
  diagonal_.delta_precision = read_rows(phones, "delta_variance", dim_, parents_, source, true).cwiseInverse();
  if (!full_) return;
  const Eigen::Index n = 2 * dim_;
  std::vector<Eigen::VectorXd> mean(phonetics::kPhoneCount);
  std::vector<Eigen::MatrixXd> cov(phonetics::kPhoneCount, Eigen::MatrixXd(n, n));
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
    const std::string name(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)));
    const nlohmann::json& entry = phones[name];
    if (!entry.contains("joint_mean") || !entry.contains("joint_covariance"))
      throw Error("phone " + name + ": full covariance model needs \"joint_mean\" and \"joint_covariance\"", source);
    mean[p] = vector_from_json(entry["joint_mean"], n, "phone " + name + " \"joint_mean\"", source);
    cov[p] = matrix_from_json(entry["joint_covariance"], n, n, "phone " + name + " \"joint_covariance\"", source);
    if (!cov[p].isApprox(cov[p].transpose(), 1e-12))
      throw Error("phone " + name + ": covariance is not symmetric", source);
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    mean[p] = mean[parents_[p]];
    cov[p] = cov[parents_[p]];
  }
  set_full_covariances(std::move(mean), std::move(cov), source);
}

}  // namespace lipmotion::dynamics
