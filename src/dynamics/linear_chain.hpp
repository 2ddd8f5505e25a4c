// The generative chain shared by dpds, slds and arhmm (all with B = I):
//   x_1 = mu_p1 + u,  x_t = A_pt x_{t-1} + nu_pt + w_t,  y_t = x_t + v_t,
//   u ~ N(0, initial_var_p1), w_t ~ N(0, process_var_pt), v_1 ~ N(0, first_output_var_p1),
//   v_t ~ N(0, output_var_pt) for t >= 2 (all diagonal).
// dpds: no u, no w; slds: all; arhmm: no v. The most likely observation sequence of each is the
// noiseless recursion x_t = A x_{t-1} + nu (the paper's "Sequence generation"): O(d) memory.
#pragma once

#include <memory>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "dynamics/model.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

struct LinearChain {
  Eigen::Index dim = 0;
  PhoneMatrix a;                        // diagonal A_p as rows (unused when `full` is set)
  std::vector<Eigen::MatrixXd> a_full;  // one d x d A_p per phone when the transition is full
  PhoneMatrix mu, nu;
  PhoneMatrix initial_var, process_var, first_output_var, output_var;  // zero where absent

  bool full() const { return !a_full.empty(); }
  // All tables sized kPhoneCount x dim and zero (a_full empty).
  void reset(Eigen::Index d);

  // Writes the noiseless trajectory for the phones (each fitted) to `out` (frames x dim,
  // row-major, preallocated). Allocation-free: the hot path of generation.
  void mean_path(std::span<const phonetics::PhoneId> phones, double* out) const;
  FeatureMatrix mean_trajectory(std::span<const phonetics::PhoneId> phones) const;
  FeatureMatrix draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const;
  std::unique_ptr<FrameStream> make_stream() const;
};

// A model that generates through a LinearChain (dpds, slds, arhmm).
class ChainModel : public DynamicsModel {
 public:
  const LinearChain& chain() const { return chain_; }

 protected:
  FeatureMatrix mean_trajectory(std::span<const phonetics::PhoneId> phones) const override {
    return chain_.mean_trajectory(phones);
  }
  FeatureMatrix draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const override {
    return chain_.draw(phones, rng);
  }
  // The stream refers to this model's chain: the model must outlive it.
  std::unique_ptr<FrameStream> make_stream() const override { return chain_.make_stream(); }

  // "transition": "diagonal" with per phone "a", or "full" with per phone "A" (rows).
  void write_transitions(nlohmann::json& json, nlohmann::json& phones) const;
  // Resets the chain and reads its transitions.
  void read_transitions(const nlohmann::json& json, const nlohmann::json& phones, const std::filesystem::path& source);

  LinearChain chain_;
};

}  // namespace lipmotion::dynamics
