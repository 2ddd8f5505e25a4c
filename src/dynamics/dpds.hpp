// The paper's Deterministic Process Dynamical System (section 3, Appendix A):
//   x_1 = mu_p1,  x_t = A_pt x_{t-1} + nu_pt,  y_1 = x_1 + v_1, v_1 ~ N(0, Sigma_p1),
//   y_t = x_t + v_t, v_t ~ N(0, R) (R shared and diagonal; per phone as an option).
// With A diagonal every dimension is its own scalar problem. Training maximises the profile
// likelihood over A: for given A, mu and nu are exact (the normal equations of eq. 1, a
// 2P x 2P SPD system per dimension for P phones), R and Sigma are exact given the residuals, and
// the gradient with respect to A is the partial gradient at that optimum (envelope theorem),
// computed by the forward recursion of eq. 2. L-BFGS runs on a = 0.999 tanh(theta), so |a| < 1.
// The paper's future work, a full A per phone, is an option: it starts from the diagonal fit.
//
// Regularisation (FitOptions::regularisation = λ, default 1): eq. 1 alone is ill-conditioned on
// little data. With a near 1 a phone's x_t = a x_{t-1} + nu hardly depends on nu and mu, nu
// trade off along the track, so the maximum-likelihood mu, nu (and the stationary mean
// nu / (1 - a) that generation converges to) run off to absurd values. The fit maximises eq. 1
// plus a Gaussian log-prior instead (a MAP estimate): for each fitted phone p with mean face m_p
// and frame variance v_p (the hmm model's Gaussian), mu_p ~ N(m_p, v_p / λ) when p starts a
// track and (I - A_p)^{-1} nu_p ~ N(m_p, v_p / λ) when p has later frames, i.e. λ frames' worth
// of the hmm's belief. It does not involve the variances, and for given A it is quadratic in
// (mu, nu) (weight λ / ((1 - a)^2 v) on nu with diagonal A), so the profile stays exact: the
// normal equations gain a diagonal term, the variance updates are unchanged, and the gradient
// in A gains the prior's partial derivative.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "dynamics/linear_chain.hpp"
#include "dynamics/model.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

// Bound on every diagonal a (and on the spectral norm of a full A): the process stays stable.
inline constexpr double kMaxTransition = 0.999;

struct DpdsParameters {
  PhoneMatrix a;                        // diagonal transition per phone
  std::vector<Eigen::MatrixXd> a_full;  // a full d x d transition per phone instead, when set
  PhoneMatrix mu, nu;                   // first-frame mean, state bias
  PhoneMatrix first_var;                // Sigma_p, the first frame's output noise
  PhoneMatrix output_var;               // R (every row equal when shared)
};

// The training problem: the tracks (relabelled to fitted phones) and what is fixed about them.
class DpdsObjective {
 public:
  DpdsObjective(std::span<const track::Track> tracks, const Parents& parents, const FitOptions& options);

  // eq. 1 summed over all tracks.
  double log_likelihood(const DpdsParameters& parameters) const;
  // The regulariser's log-prior (0 when λ = 0), up to a constant; with diagonal A unless
  // a_full is set.
  double log_prior(const DpdsParameters& parameters) const;
  // What the fit maximises: log_likelihood + log_prior.
  double objective(const DpdsParameters& parameters) const {
    return log_likelihood(parameters) + log_prior(parameters);
  }
  // d objective / da_p (rows: phones, columns: dimensions): eq. 1's by the forward recursion of
  // eq. 2, plus the prior's, with mu, nu, R, Sigma held at their values in `parameters`.
  PhoneMatrix gradient_a(const DpdsParameters& parameters) const;
  // For the transitions `a`, sets parameters to a and the exact maximisers of mu, nu, R, Sigma
  // (alternating the weighted normal equations and the variances to convergence; the variances
  // in `parameters` on entry are the starting point) and returns the profile objective.
  double profile(const PhoneMatrix& a, DpdsParameters& parameters) const;

  // With full transitions (a_full set) mu and nu no longer decouple by dimension: they are
  // optimised with A. Sets the variances to their exact maximisers given the residuals and
  // returns the objective there.
  double profile_variances(DpdsParameters& parameters) const;
  // The objective's d/dA_p, d/dmu, d/dnu at the given parameters (full transitions). eq. 1's by
  // the adjoint recursion g_T = W_T e_T, g_t = W_t e_t + A_{p_{t+1}}' g_{t+1} (e_t = y_t - x_t,
  // W the noise precision): dL/dA_n = sum g_t x_{t-1}' over t >= 2 with p_t = n,
  // dL/dnu_n = sum g_t, dL/dmu_n = sum g_1. The prior's, with s = (I - A)^{-1} nu,
  // r = (λ / v) (s - m) and z = (I - A)^{-T} r: -z s' for A, -z for nu, -(λ / v)(mu - m) for mu.
  void full_gradient(const DpdsParameters& parameters, std::vector<Eigen::MatrixXd>& d_a, PhoneMatrix& d_mu,
                     PhoneMatrix& d_nu) const;

  // Sets mu of the fitted phones that start no track to their mean face.
  void steady_start(DpdsParameters& parameters) const;

  std::size_t frames() const { return phones_.size(); }
  Eigen::Index dim() const { return y_.cols(); }
  // Variances to start the alternation from: every dimension's overall variance.
  void initial_variances(DpdsParameters& parameters) const;

 private:
  struct NormalEquations;
  struct Residuals;
  void accumulate(const PhoneMatrix& a, const PhoneMatrix& weights, NormalEquations& total) const;
  void solve(const NormalEquations& equations, DpdsParameters& parameters) const;
  Residuals residuals(const DpdsParameters& parameters) const;
  double update_variances(const Residuals& residuals, DpdsParameters& parameters) const;
  double evaluate(const Residuals& residuals, const DpdsParameters& parameters) const;
  bool regularised() const { return regularisation_ > 0.0; }
  // Where the prior applies: p starts a track (its mu), p has later frames (its nu).
  bool has_mu_prior(int phone) const { return regularised() && first_count_[static_cast<std::size_t>(phone)] > 0.0; }
  bool has_nu_prior(int phone) const { return regularised() && rest_count_[static_cast<std::size_t>(phone)] > 0.0; }
  // (I - A_p)^{-1} nu_p with the diagonal or the full transition.
  Eigen::RowVectorXd stationary_mean(const DpdsParameters& parameters, int phone) const;

  FeatureMatrix y_;                         // every frame of every track, in order
  std::vector<phonetics::PhoneId> phones_;  // the frame's (fitted) phone
  std::vector<std::size_t> starts_;         // first frame of each track, then frames()
  TrackChunks chunks_;
  Parents parents_;
  bool per_phone_output_;
  Eigen::VectorXd floor_;
  std::array<double, phonetics::kPhoneCount> first_count_{};  // tracks starting with each phone
  PhoneMatrix first_sum_;                                     // sum of their first frames
  std::array<double, phonetics::kPhoneCount> rest_count_{};   // later frames (t >= 2) per phone
  std::size_t min_first_frames_;
  unsigned threads_;
  double regularisation_;        // λ
  PhoneMatrix prior_mean_;       // m_p: each phone's mean face
  PhoneMatrix prior_precision_;  // λ / v_p
};

class DpdsModel final : public ChainModel {
 public:
  ModelKind kind() const override { return ModelKind::dpds; }
  double log_likelihood(const track::Track& track) const override;

 protected:
  void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) override;
  void write_parameters(nlohmann::json& json) const override;
  void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) override;

 private:
  void fit_full_transitions(const DpdsObjective& objective, DpdsParameters& parameters, const FitOptions& options);
  bool per_phone_output_ = false;
};

}  // namespace lipmotion::dynamics
