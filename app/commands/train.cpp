// lipmotion train --model KIND TRACKS... -o MODEL.json [options]: fits a dynamical model of the
// face to frame-labelled tracks (CONTRACT §8).
#include <memory>
#include <string>

#include "command.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/tasks.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<dynamics::TrainOptions>();
  auto kind = std::make_shared<std::string>();
  auto fps = std::make_shared<std::string>();
  auto per_phone = std::make_shared<bool>(false);
  auto shared = std::make_shared<bool>(false);
  dynamics::FitOptions& fit = options->fit;
  app.add_option("--model", *kind,
                 "dpds (the paper's model), slds, brand (voice puppetry, MLPG), hmm (mean face per phone), arhmm")
      ->required();
  app.add_option("tracks", options->inputs, "Frame-labelled *.track.csv files, or folders of them")->required();
  app.add_option("-o,--output", options->output, "Model file to write (.json)")->required();
  auto* fps_option = app.add_option("--fps", *fps, "Frame rate of tracks that have no '# fps=' line");
  app.add_option("--min-phone-frames", fit.min_phone_frames,
                 "Phones with fewer frames share the parameters of SIL (or the most frequent phone), with a warning")
      ->capture_default_str();
  app.add_option("--min-first-frames", fit.min_first_frames,
                 "dpds/slds/arhmm: phones starting fewer tracks share a pooled first-frame variance")
      ->capture_default_str();
  app.add_option("--variance-floor", fit.variance_floor, "Variance floor, as a fraction of each feature's variance")
      ->capture_default_str();
  app.add_option("--iterations", fit.max_iterations, "Maximum L-BFGS (dpds) or EM (slds) iterations")->capture_default_str();
  app.add_option("--tolerance", fit.tolerance, "Stop when the log-likelihood per frame gains less than this")
      ->capture_default_str();
  app.add_flag("--full-transition", fit.full_transition, "dpds, arhmm: a full d x d transition matrix per phone (dpds: starts from the diagonal fit)");
  auto* per_phone_flag = app.add_flag("--per-phone-output-noise", *per_phone, "dpds: output noise R per phone (default shared)");
  app.add_flag("--shared-output-noise", *shared, "slds: one output noise R for all phones (default per phone)")
      ->excludes(per_phone_flag);
  app.add_flag("--full-covariance", fit.full_covariance, "brand: full covariance over [y, Δy] (block-banded MLPG)");
  app.add_option("--threads", fit.threads, "Threads (default: all cores; results do not depend on it)");
  return [options, kind, fps, fps_option, per_phone, shared]() {
    options->kind = dynamics::parse_kind(*kind);
    if (fps_option->count() > 0) options->fps = FrameRate::parse(*fps);
    if (*per_phone) options->fit.per_phone_output_noise = true;
    if (*shared) options->fit.per_phone_output_noise = false;
    dynamics::train_model(*options);
  };
}

const bool registered = register_command({"train", "Train a dynamical face model (dpds, slds, brand, hmm, arhmm) on tracks", 70, setup});

}  // namespace
}  // namespace lipmotion::cli
