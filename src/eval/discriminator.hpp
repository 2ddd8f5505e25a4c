// A perceptual proxy beside the paper's errors: how easily a simple classifier tells generated
// tracks from real ones. The paper's test subjects judged realism by eye; a model that matches
// the real face's errors can still be told apart by how it moves (over-smoothing, jitter).
//
// Each track is cut into windows of `window` frames (every `hop` frames). A window's features,
// per face feature k: the log RMS of its first and second differences, the log standard
// deviation, and the log power in three modulation bands (below 2 Hz, 2–5 Hz, above 5 Hz; a Hann
// window's periodogram). L2-regularised logistic regression (Newton's method on the penalised
// log-likelihood, features standardised on the training windows) is trained on real against
// generated windows and scored on held-out ones: the sequences are split into folds, a real track
// and the track generated for the same sequence always in the same fold. The figure is the ROC
// AUC (Mann–Whitney) of the held-out scores per fold, with a Student-t interval over the folds:
// 0.5 is indistinguishable, 1 always told apart. Restricted to one of the six window measures
// (`measures`), the same classifier says which kind of motion gives a generator away.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/feature_matrix.hpp"
#include "eval/interval.hpp"

namespace lipmotion::eval {

// A window's measures of one face feature, in their column order.
enum class WindowMeasure { velocity, acceleration, deviation, band_below_2hz, band_2_to_5hz, band_above_5hz };
inline constexpr std::array<WindowMeasure, 6> kWindowMeasures = {
    WindowMeasure::velocity,       WindowMeasure::acceleration,  WindowMeasure::deviation,
    WindowMeasure::band_below_2hz, WindowMeasure::band_2_to_5hz, WindowMeasure::band_above_5hz};
std::string_view window_measure_name(WindowMeasure measure);

struct DiscriminatorOptions {
  std::size_t window = 25;  // frames (one second at 25 fps)
  std::size_t hop = 12;
  std::size_t folds = 5;
  double ridge = 1.0;      // the L2 penalty on the standardised weights
  double fps = 25.0;       // for the modulation bands
  std::uint64_t seed = 1;  // of the fold shuffle
  // The face features the classifier sees (empty: all).
  std::vector<Eigen::Index> features;
  // The window measures it sees of each (empty: all six).
  std::vector<WindowMeasure> measures;
};

struct DiscriminatorResult {
  Interval auc;             // over the folds
  std::size_t windows = 0;  // real and generated, in all
};

// The window features (rows: windows; columns: per face feature used, its measures used).
Eigen::MatrixXd window_features(const FeatureMatrix& track, const DiscriminatorOptions& options);

// The ROC AUC of scores for positives against negatives (ties count a half).
double roc_auc(std::span<const double> positive, std::span<const double> negative);

// real[i] and generated[i] belong to the same sequence; Error when there are fewer sequences
// than folds or no track is as long as a window.
DiscriminatorResult discriminate(std::span<const FeatureMatrix> real, std::span<const FeatureMatrix> generated,
                                 const DiscriminatorOptions& options);

}  // namespace lipmotion::eval
