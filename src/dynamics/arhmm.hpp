// The autoregressive HMM with known labels (process noise only, the paper's [11]):
//   y_1 ~ N(mu_p1, Sigma_p1),  y_t = A_pt y_{t-1} + nu_pt + w_t,  w_t ~ N(0, Q_pt).
// Fitted in closed form: per phone, the least-squares regression of y_t on y_{t-1} over the
// frames labelled with it (diagonal A per dimension with |a| <= 0.999, or a full A as an option).
#pragma once

#include "dynamics/linear_chain.hpp"
#include "dynamics/model.hpp"

namespace lipmotion::dynamics {

class ArHmmModel final : public ChainModel {
 public:
  ModelKind kind() const override { return ModelKind::arhmm; }
  double log_likelihood(const track::Track& track) const override;

 protected:
  void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) override;
  void write_parameters(nlohmann::json& json) const override;
  void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) override;

 private:
  void fit_full_transitions(std::span<const track::Track> tracks, const Eigen::VectorXd& floor);
};

}  // namespace lipmotion::dynamics
