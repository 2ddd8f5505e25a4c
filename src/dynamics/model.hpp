// The family of dynamical models of the face (docs/DYNAMICS.md, "Model kinds"): each learns, from frame-labelled
// tracks, how the face features move through each phone, and generates features for a new
// sequence of per-frame phones. One interface, five kinds (dpds, slds, brand, hmm, arhmm).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/frame_rate.hpp"
#include "dynamics/audio_conditioning.hpp"
#include "phonetics/phone_set.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics {

// The seed the residual process draws with unless a caller gives another.
inline constexpr std::uint64_t kDefaultResidualSeed = 2014;

enum class ModelKind { dpds, slds, brand, hmm, arhmm };

std::string_view kind_name(ModelKind kind);
// "dpds", "slds", "brand", "hmm", "arhmm"; UsageError for anything else.
ModelKind parse_kind(std::string_view name);

// The motion filter learnt after every model's fit (dynamics/motion_filter.hpp).
struct MotionFilterOptions {
  bool enabled = true;
  int past = 6;    // taps on earlier frames of the most likely path
  int future = 2;  // taps on later frames: the filter's latency when streaming
  // The filtered paths' velocity RMS as a fraction of the real tracks' (on the training data):
  // below 1, since each step towards the real motion costs error on unseen clips (docs/EVALUATION.md).
  double velocity_target = 0.9;
  // The most their acceleration RMS may reach, likewise.
  double acceleration_target = 1.1;
  // The least their RMS deviation from the training mean may be, as a fraction of that of the
  // training tracks' per-phone mean faces (a global variance, Toda and Tokuda 2007, of the part
  // the phones explain): a most likely path under-reaches the extremes (the mouth opens too little
  // at open vowels, closes too little in silence). Above 1: the filtered paths already stray as
  // far as the mean faces on most features; 1.3 is the value chosen in docs/EVALUATION.md. 0: no
  // such bound.
  double variance_target = 1.3;
  void validate() const;  // UsageError on absurd values
};

// The residual process learnt after the motion filter (dynamics/residual_process.hpp).
struct ResidualOptions {
  // Off unless asked: on held-out GRID s1 it lowers the discriminator's AUC but raises L1 by more
  // than the motion filter's whole allowance (docs/EVALUATION.md).
  bool enabled = false;
  int order = 2;  // of its autoregression per feature
  // The fraction of the real velocity variance the process supplies: the motion filter then
  // aims at √(1 − share) of its velocity, acceleration and variance targets, the process makes up the
  // velocity the filtered paths lack.
  double share = 0.6;
  void validate() const;  // UsageError on absurd values
};

// Training options (one struct for the family; each model reads the fields that concern it).
struct FitOptions {
  // Phones with fewer training frames than this are not fitted: their frames join the
  // articulatorily nearest phone that has enough, whose parameters they share (dynamics/
  // backoff.hpp, docs/PHONES.md), with a warning.
  std::size_t min_phone_frames = 10;
  // dpds, slds, arhmm: phones that start fewer sequences than this do not rely on their own
  // first frames alone: slds and arhmm pool them with the phone's frames in all contexts, dpds
  // puts a phone that starts none at its mean face.
  std::size_t min_first_frames = 5;
  // Variances never drop below this fraction of the dimension's variance over all frames.
  double variance_floor = 1e-4;
  // Quasi-Newton iterations (dpds) or EM iterations (slds).
  int max_iterations = 300;
  // Stop when the per-frame log-likelihood improves by less than this between iterations.
  double tolerance = 1e-9;
  // dpds, arhmm: an unrestricted d x d transition matrix per phone instead of a diagonal one.
  bool full_transition = false;
  // dpds: output noise R per phone instead of shared; slds: R per phone (its default) or shared.
  std::optional<bool> per_phone_output_noise;
  // dpds: strength λ of a Gaussian prior on each phone's first-frame mean mu and stationary mean
  // (I - A)^{-1} nu, centred on the phone's mean face with λ times the precision of its frames
  // (the hmm model's Gaussian for the phone): worth λ frames of the phone. On little data (a
  // near 1, mu and nu nearly collinear) it keeps them bounded; with hundreds of frames per phone
  // it changes the fit negligibly. 0 gives the maximum-likelihood fit.
  double regularisation = 1.0;
  // brand: a full covariance over [y, Δy] per phone (block-banded generation).
  bool full_covariance = false;
  // Threads for training (0: all cores). Results do not depend on it.
  unsigned threads = 0;
  MotionFilterOptions motion_filter;
  ResidualOptions residual;
  // Learnt by fit_audio_conditioning() when the tracks come with their audio.
  AudioConditioningOptions audio;

  void validate() const;  // UsageError on absurd values
  // Every option, for records of how a model was trained (reports, cache keys).
  nlohmann::json to_json() const;
};

// The version of what training makes of the same tracks and options: raised whenever a change to
// the fitting changes the models, so that caches keyed on it retrain.
inline constexpr int kTrainingAlgorithmVersion = 3;

// Frames fed one phone at a time, coming out as soon as they are determined.
class FrameStream {
 public:
  virtual ~FrameStream() = default;
  // The phone of the next frame (after backoff the model knows every phone).
  virtual void push(phonetics::PhoneId phone) = 0;
  // No more phones: every remaining frame becomes ready.
  virtual void finish() = 0;
  // Writes the next ready frame (dim values) to `out` and returns true; false when none is ready.
  virtual bool pop(double* out) = 0;
  // How many later phones a frame needs before it is ready (0: ready on its own push).
  virtual std::size_t latency() const = 0;
};

class MotionFilter;
class ResidualProcess;

// How a trajectory is generated: the model's most likely path through its motion filter, with
// its audio conditioning (given the audio) and its residual process added (each when the model
// has one; the default), the filtered and conditioned path alone (smooth), the paper's plain most
// likely path, or as the default but with the filter run live, without its future taps' wait
// (motion_filter.hpp, FilterTiming::live) and without the audio conditioning, which waits for its context.
enum class Generation { motion_filtered, smooth, plain, live };
// Whether a generation adds the model's residual process.
constexpr bool adds_residual(Generation generation) {
  return generation == Generation::motion_filtered || generation == Generation::live;
}
// Whether a generation adds the model's audio conditioning when it has the audio.
constexpr bool adds_audio_conditioning(Generation generation) {
  return generation == Generation::motion_filtered || generation == Generation::smooth;
}

class DynamicsModel {
 public:
  virtual ~DynamicsModel() = default;

  virtual ModelKind kind() const = 0;
  Eigen::Index dim() const { return dim_; }
  const FrameRate& fps() const { return fps_; }
  // The phone whose parameters each phone uses (itself when it was fitted).
  const std::array<phonetics::PhoneId, phonetics::kPhoneCount>& parents() const { return parents_; }

  // Fits the model to labelled tracks (same dimension and frame rate, every frame labelled).
  // `sources` (optional, one per track) names the tracks in error messages.
  void fit(std::span<const track::Track> tracks, const FitOptions& options,
           std::span<const std::filesystem::path> sources = {});

  // Log-likelihood of the track's features given its phones, per frame (total / frames), as
  // the paper reports it. For brand the density is over [y, Δy] (twice the features).
  virtual double log_likelihood(const track::Track& track) const = 0;
  // The most likely feature trajectory for the per-frame phones (frames x d), through the motion
  // filter unless `generation` is plain or the model has none, with the audio conditioning's
  // correction when `audio` (the sequence's audio features, a row per frame) is given, the model
  // has the conditioning and the generation adds it, and with a draw of the residual process (from
  // `seed`) when `generation` is motion_filtered and the model has one.
  FeatureMatrix most_likely(std::span<const phonetics::PhoneId> phones,
                            Generation generation = Generation::motion_filtered,
                            std::uint64_t seed = kDefaultResidualSeed, const FeatureMatrix* audio = nullptr) const;
  // A draw from the model for the per-frame phones.
  FeatureMatrix sample(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const;
  // The streaming form of most_likely; it warns once per backed-off phone. The stream reads
  // this model's parameters: the model must outlive it. The motion filter adds its future taps to
  // the latency, except in live generation (its live form waits for none).
  std::unique_ptr<FrameStream> stream(Generation generation = Generation::motion_filtered,
                                      std::uint64_t seed = kDefaultResidualSeed) const;
  // The filter learnt with the model; null for models trained without one (or before it existed).
  const MotionFilter* motion_filter() const { return motion_filter_.get(); }
  // The residual process likewise.
  const ResidualProcess* residual_process() const { return residual_.get(); }
  // The audio conditioning likewise (null unless fit_audio_conditioning() learnt one).
  const AudioConditioning* audio_conditioning() const { return audio_conditioning_.get(); }

  // After fit(): learns the audio conditioning from the same training tracks and their audio
  // features (one matrix per track, a row per frame, of the recipe `features` names), fitted to
  // the model's smooth paths for them. Replaces any conditioning it had; none when
  // options.enabled is false. Error when a track's audio does not fit it.
  void fit_audio_conditioning(std::span<const track::Track> tracks, std::span<const FeatureMatrix> audio,
                              const AudioConditioningOptions& options, std::string features, unsigned threads = 0,
                              std::span<const std::filesystem::path> sources = {});

  // The face model whose parameters this model generates (AamModel::id(), from the training
  // tracks' `face_model_id`); empty when the tracks did not say.
  const std::string& face_model_id() const { return face_model_id_; }
  void set_face_model_id(std::string id) { face_model_id_ = std::move(id); }

  nlohmann::json to_json() const;
  // Replaces this model's parameters by the file's; Error on anything inconsistent.
  void from_json(const nlohmann::json& json, const std::filesystem::path& source);

 protected:
  // The phones a model fits and the data it sees: relabelled so that every frame carries a
  // phone with its own parameters (its parent).
  virtual void fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) = 0;
  // The generators, given phones already mapped to their parents.
  virtual FeatureMatrix mean_trajectory(std::span<const phonetics::PhoneId> phones) const = 0;
  virtual FeatureMatrix draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const = 0;
  virtual std::unique_ptr<FrameStream> make_stream() const = 0;
  virtual void write_parameters(nlohmann::json& json) const = 0;
  virtual void read_parameters(const nlohmann::json& json, const std::filesystem::path& source) = 0;

  // Maps phones to their parents, warning once per call about phones that back off; Error on
  // a frame without a phone.
  std::vector<phonetics::PhoneId> resolve(std::span<const phonetics::PhoneId> phones) const;
  // Learns the motion filter from the relabelled training tracks and the model's paths for them.
  void fit_motion_filter(std::span<const track::Track> tracks, const MotionFilterOptions& options);
  // Learns the residual process from the relabelled training tracks and the model's (filtered)
  // paths for them.
  void fit_residual(std::span<const track::Track> tracks, const ResidualOptions& options, double velocity_target);
  // Checks that the track fits this model (dimension, labels, finite values).
  void check_track(const track::Track& track) const;

  Eigen::Index dim_ = 0;
  FrameRate fps_;
  std::string face_model_id_;
  std::array<phonetics::PhoneId, phonetics::kPhoneCount> parents_{};
  std::shared_ptr<const MotionFilter> motion_filter_;
  std::shared_ptr<const ResidualProcess> residual_;
  std::shared_ptr<const AudioConditioning> audio_conditioning_;
};

std::unique_ptr<DynamicsModel> make_model(ModelKind kind);

// Model files: JSON with "format", "kind" and "version", validated on load.
void save_model(const DynamicsModel& model, const std::filesystem::path& path);
std::unique_ptr<DynamicsModel> load_model(const std::filesystem::path& path);

}  // namespace lipmotion::dynamics
