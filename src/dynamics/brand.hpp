// Brand's voice-puppetry HMM with known labels: per phone a Gaussian over [y_t, Δy_t],
// Δy_t = y_t - y_{t-1} (t >= 2; the first frame has only its static term), diagonal (or full
// as an option). Generation is the most likely trajectory (MLPG, mlpg.hpp). Its stream needs
// lookahead: a frame is final only once the phones after it are known; the stream emits frame
// t when frame t + lookahead() has arrived, solving the system truncated there (the influence
// of later frames decays geometrically), and the remaining frames exactly at finish().
#pragma once

#include "dynamics/mlpg.hpp"
#include "dynamics/model.hpp"

namespace lipmotion::dynamics {

class BrandModel final : public DynamicsModel {
 public:
  ModelKind kind() const override { return ModelKind::brand; }
  double log_likelihood(const track::Track& track) const override;
  // Frames of lookahead of the stream (default 25: one second at 25 fps).
  void set_stream_lookahead(std::size_t frames) { lookahead_ = frames; }

 protected:
  void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) override;
  FeatureMatrix mean_trajectory(std::span<const phonetics::PhoneId> phones) const override;
  FeatureMatrix draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const override;
  std::unique_ptr<FrameStream> make_stream() const override;
  void write_parameters(nlohmann::json& json) const override;
  void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) override;

 private:
  void fit_full(std::span<const track::Track> tracks, const Eigen::VectorXd& floor);
  void set_full_covariances(std::vector<Eigen::VectorXd> mean, std::vector<Eigen::MatrixXd> covariance,
                            const std::filesystem::path& source);
  bool full_ = false;
  DiagonalTrajectoryModel diagonal_;  // also the variances' source when full_ is false
  std::vector<Eigen::VectorXd> full_mean_;
  std::vector<Eigen::MatrixXd> full_covariance_;
  FullTrajectoryModel full_model_;  // precisions of full_covariance_
  std::size_t lookahead_ = 25;
};

}  // namespace lipmotion::dynamics
