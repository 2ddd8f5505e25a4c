// The training options of the dynamical models, bound the same way wherever a command trains
// them (`lipmotion train`, `lipmotion evaluate`).
#pragma once

#include <functional>
#include <memory>

#include <CLI/CLI.hpp>

#include "dynamics/model.hpp"

namespace lipmotion::cli {

// Adds the options to `app`, writing into `fit` (which must outlive the parse); the returned
// function completes `fit` from the output-noise flags once the command line is parsed.
inline std::function<void()> add_fit_options(CLI::App& app, dynamics::FitOptions& fit) {
  auto per_phone = std::make_shared<bool>(false);
  auto shared = std::make_shared<bool>(false);
  app.add_option("--min-phone-frames", fit.min_phone_frames,
                 "Phones with fewer training frames join the articulatorily nearest phone (docs/PHONES.md)")
      ->capture_default_str();
  app.add_option(
         "--min-first-frames", fit.min_first_frames,
         "dpds/slds/arhmm: phones starting fewer tracks pool their first frames with their frames in all contexts")
      ->capture_default_str();
  app.add_option("--variance-floor", fit.variance_floor, "Variance floor, as a fraction of each feature's variance")
      ->capture_default_str();
  app.add_option("--iterations", fit.max_iterations, "Maximum L-BFGS (dpds) or EM (slds) iterations")
      ->capture_default_str();
  app.add_option("--tolerance", fit.tolerance, "Stop training when the log-likelihood per frame gains less than this")
      ->capture_default_str();
  app.add_flag("--full-transition", fit.full_transition,
               "dpds, arhmm: a full d x d transition matrix per phone (dpds: starts from the diagonal fit)");
  auto* per_phone_flag =
      app.add_flag("--per-phone-output-noise", *per_phone, "dpds: output noise R per phone (default shared)");
  app.add_flag("--shared-output-noise", *shared, "slds: one output noise R for all phones (default per phone)")
      ->excludes(per_phone_flag);
  app.add_option("--regularisation", fit.regularisation,
                 "dpds: weight, in frames, of a prior pulling each phone's first-frame and stationary means "
                 "towards its mean face (0: maximum likelihood)")
      ->capture_default_str();
  app.add_flag("--full-covariance", fit.full_covariance, "brand: full covariance over [y, Δy] (block-banded MLPG)");
  app.add_flag("!--no-motion-filter", fit.motion_filter.enabled,
               "Learn no motion filter: generation gives the paper's plain most likely path");
  app.add_option("--motion-filter-past", fit.motion_filter.past, "Motion filter taps on earlier frames")
      ->capture_default_str();
  app.add_option("--motion-filter-future", fit.motion_filter.future,
                 "Motion filter taps on later frames (its latency when streaming)")
      ->capture_default_str();
  app.add_option(
         "--motion-velocity", fit.motion_filter.velocity_target,
         "The generated paths' velocity RMS as a fraction of the training tracks' (motion filter and residual process)")
      ->capture_default_str();
  app.add_option("--motion-acceleration", fit.motion_filter.acceleration_target,
                 "The most the motion filter's acceleration RMS may reach, as a fraction of the training tracks'")
      ->capture_default_str();
  app.add_option("--motion-variance", fit.motion_filter.variance_target,
                 "The least the motion filter's RMS deviation from the mean may be, as a fraction of the training "
                 "tracks' per-phone mean faces' (global variance; 0: no bound; 1.3 opens the mouth as far as the "
                 "speaker on GRID s1, docs/EVALUATION.md)")
      ->capture_default_str();
  app.add_flag("--residual-process,!--no-residual-process", fit.residual.enabled,
               "Learn a residual process too: generation adds a seeded draw of the real tracks' motion "
               "around the filtered path (docs/DYNAMICS.md)");
  app.add_option("--residual-order", fit.residual.order, "Order of the residual process's autoregression per feature")
      ->capture_default_str();
  app.add_option(
         "--residual-share", fit.residual.share,
         "The fraction of the real velocity variance the residual process supplies (the motion filter the rest)")
      ->capture_default_str();
  app.add_flag("!--no-audio-conditioning", fit.audio.enabled,
               "Learn no audio conditioning even when the tracks' audio is given (--audio)");
  app.add_option("--audio-context", fit.audio.context,
                 "Audio conditioning: video frames of audio on either side of a frame")
      ->capture_default_str();
  app.add_option("--audio-smoothing", fit.audio.smoothing,
                 "Audio conditioning: passes of [1/4 1/2 1/4] over its correction")
      ->capture_default_str();
  app.add_flag("!--audio-common-only", fit.audio.per_class,
               "Audio conditioning: one regression for every phone (default: a part per visemic class too)");
  return [&fit, per_phone, shared]() {
    if (*per_phone) fit.per_phone_output_noise = true;
    if (*shared) fit.per_phone_output_noise = false;
  };
}

}  // namespace lipmotion::cli
