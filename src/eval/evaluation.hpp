// The paper's evaluation (section 4, Figure 4): cross-validation split by sequences. For each
// partition and model, the model is trained on the training sequences, generates the most likely
// trajectory for each test sequence's phones, and is scored against the real features; the
// scores of the partitions give each model's mean and a confidence interval of its true error,
// and paired differences between models say which differences are significant.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/frame_rate.hpp"
#include "dynamics/model.hpp"
#include "dynamics/tasks.hpp"
#include "eval/discriminator.hpp"
#include "eval/folds.hpp"
#include "eval/interval.hpp"
#include "eval/metrics.hpp"
#include "eval/mouth_opening.hpp"
#include "face/aam_model.hpp"
#include "track/track.hpp"

namespace lipmotion::eval {

inline constexpr std::size_t kDefaultFolds = 10;
inline constexpr std::uint64_t kDefaultSeed = 2007;
inline constexpr double kConfidence = 0.95;

// `lipmotion evaluate` (docs/EVALUATION.md).
struct EvaluateOptions {
  std::vector<std::filesystem::path> inputs;  // *.track.csv files or folders of them
  std::vector<dynamics::ModelKind> models = {dynamics::ModelKind::dpds, dynamics::ModelKind::slds,
                                             dynamics::ModelKind::brand, dynamics::ModelKind::hmm};
  std::optional<std::size_t> folds;            // k-fold (default kDefaultFolds) …
  std::optional<std::uint64_t> seed;           // … shuffled with this seed (default kDefaultSeed)
  std::optional<std::filesystem::path> split;  // or one fixed train/test split (folds.hpp)
  std::optional<FrameRate> fps;                // for tracks without a `# fps=` line
  dynamics::FitOptions fit;                    // the same for every model (each reads its fields)
  dynamics::Generation generation = dynamics::Generation::motion_filtered;  // or the paper's plain path
  // The tracks' recordings: every model also learns its audio conditioning on each partition's
  // training tracks and generates the test tracks with their audio (dynamics/audio_conditioning.hpp).
  std::optional<dynamics::TrackAudio> audio;
  bool discriminator = true;         // the real-vs-generated discriminator (discriminator.hpp)
  std::filesystem::path face_model;  // the tracks' face model: the mouth openings (mouth_opening.hpp)
  unsigned threads = 0;              // 0: all cores; results do not depend on it
  bool figures = true;               // draw the figures with gnuplot
  std::filesystem::path output;      // REPORT_DIR
  void validate() const;             // UsageError on absurd or conflicting options
};

// What is evaluated and how.
struct EvaluationSetup {
  std::vector<dynamics::ModelKind> models;
  std::vector<Partition> partitions;
  bool fixed_split = false;           // one given partition instead of k folds
  std::uint64_t seed = kDefaultSeed;  // of the k-fold shuffle
  std::optional<std::filesystem::path> split_file;
  dynamics::FitOptions fit;
  dynamics::Generation generation = dynamics::Generation::motion_filtered;
  // Per sequence, its audio features, when the models are audio-conditioned (empty otherwise).
  std::shared_ptr<const std::vector<FeatureMatrix>> audio;
  std::string audio_recipe;
  bool discriminator = true;
  std::shared_ptr<const face::AamModel> face_model;  // when given, the mouth openings are measured
  unsigned threads = 0;
};

// One model trained and tested on one partition.
struct FoldResult {
  MetricValues values{};                 // pooled over all frames of the test set
  Eigen::VectorXd feature_correlations;  // per feature, pooled likewise
  std::vector<MetricValues> sequences;   // per test sequence, in Partition::test order
  std::size_t backed_off_frames = 0;     // test frames whose phone the model had not fitted
  std::vector<FeatureMatrix> generated;  // per test sequence, for the discriminator
};

// How well a classifier tells a model's tracks from the real ones, on every feature and on the
// first alone (the largest mode of the face model), and on every feature through one window
// measure at a time (what gives the model away; in kWindowMeasures' order).
struct DiscriminatorSummary {
  DiscriminatorResult all_features, first_feature;
  std::vector<DiscriminatorResult> by_measure;
};

struct ModelDifference {
  std::size_t a = 0, b = 0;  // indices into models
  Metric metric = Metric::l1;
  PairedTest test;  // of a − b
};

struct Evaluation {
  EvaluationSetup setup;
  std::vector<std::string> ids;                // per sequence
  std::vector<std::filesystem::path> sources;  // per sequence (may be empty)
  std::vector<std::size_t> frames;             // per sequence
  Eigen::Index dim = 0;
  FrameRate fps;
  std::vector<std::vector<FoldResult>> results;  // [partition][model]
  // Over the units (the folds; with a fixed split, the test sequences): [model][metric].
  std::vector<std::array<Interval, kMetricCount>> summary;
  std::vector<ModelDifference> differences;  // every metric, every pair a < b
  // Per model, when setup.discriminator and there are enough test sequences (else empty, with
  // the reason in discriminator_problem).
  std::vector<DiscriminatorSummary> discriminator;
  std::string discriminator_problem;
  // With setup.face_model: the real test tracks' mouth openings and each model's ([model]).
  std::optional<MouthOpening> real_mouth;
  std::vector<MouthOpening> generated_mouth;

  // "folds" or "test sequences".
  std::string_view unit_name() const;
  // The values the summary of `metric` is computed from, [model][unit]: the fold values, or
  // with a fixed split the per-sequence values (sequences where the measure is undefined, such
  // as a velocity ratio of a one-frame sequence, are left out for every model).
  std::vector<std::vector<double>> unit_values(Metric metric) const;
};

// Checks that the tracks can be evaluated together (frames, same dimension and frame rate,
// every frame labelled), naming the offending file.
void check_tracks(std::span<const track::Track> tracks, std::span<const std::filesystem::path> sources);

// Trains and tests every model on every partition, (partition, model) pairs in parallel; the
// result does not depend on the number of threads.
Evaluation cross_validate(std::span<const track::Track> tracks, std::span<const std::string> ids,
                          std::span<const std::filesystem::path> sources, EvaluationSetup setup);

// Reads the tracks, cross-validates and writes the report into options.output (report.hpp).
void evaluate(const EvaluateOptions& options);

}  // namespace lipmotion::eval
