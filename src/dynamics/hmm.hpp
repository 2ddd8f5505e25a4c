// The paper's baseline HMM: one diagonal Gaussian per phone; it generates each frame's phone
// mean (the "mean face"), which is its most likely trajectory.
#pragma once

#include "dynamics/model.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

class HmmModel final : public DynamicsModel {
 public:
  ModelKind kind() const override { return ModelKind::hmm; }
  double log_likelihood(const track::Track& track) const override;

 protected:
  void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) override;
  FeatureMatrix mean_trajectory(std::span<const phonetics::PhoneId> phones) const override;
  FeatureMatrix draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const override;
  std::unique_ptr<FrameStream> make_stream() const override;
  void write_parameters(nlohmann::json& json) const override;
  void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) override;

 private:
  PhoneMatrix mean_, variance_;
};

}  // namespace lipmotion::dynamics
