// The switching linear dynamical system with known labels and B = I (the paper's SLDS):
//   x_1 ~ N(mu_p1, Sigma_p1),  x_t = A_pt x_{t-1} + nu_pt + w_t, w_t ~ N(0, Q_pt),
//   y_t = x_t + v_t, v_t ~ N(0, R_pt)   (A, Q, R, Sigma diagonal; R per phone or shared).
// With the labels known it is a linear-Gaussian state space model: EM with a Kalman filter
// (Joseph-form updates) and an RTS smoother; with everything diagonal each dimension is its own
// scalar filter. Every M-step is the exact constrained maximum (|a| <= 0.999, variance floors),
// so the likelihood never drops. In the chain: initial_var = Sigma, process_var = Q,
// first_output_var = output_var = R.
#pragma once

#include <vector>

#include "dynamics/linear_chain.hpp"
#include "dynamics/model.hpp"

namespace lipmotion::dynamics {

class SldsModel final : public ChainModel {
 public:
  ModelKind kind() const override { return ModelKind::slds; }
  double log_likelihood(const track::Track& track) const override;
  // Total log-likelihood of the training tracks after each EM iteration (from the last fit).
  const std::vector<double>& training_log_likelihoods() const { return history_; }

 protected:
  void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) override;
  void write_parameters(nlohmann::json& json) const override;
  void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) override;

 private:
  bool per_phone_output_ = true;
  std::vector<double> history_;
};

}  // namespace lipmotion::dynamics
