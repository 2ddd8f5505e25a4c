// lipmotion train --model KIND TRACKS... -o MODEL.json [options]: fits a dynamical model of the
// face to frame-labelled tracks (docs/DYNAMICS.md).
#include <memory>
#include <string>

#include "audio_option.hpp"
#include "command.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/tasks.hpp"
#include "fit_options.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<dynamics::TrainOptions>();
  auto kind = std::make_shared<std::string>();
  auto fps = std::make_shared<std::string>();
  auto audio = std::make_shared<std::vector<std::filesystem::path>>();
  dynamics::FitOptions& fit = options->fit;
  app.footer(
      "Examples:\n"
      "  lipmotion train --model dpds data/grid_s1/tracks -o dpds.json\n"
      "  lipmotion train --model dpds data/grid_s1/tracks --audio data/grid_s1/video -o dpds.json   # with its audio "
      "conditioning\n"
      "  lipmotion train --model slds tracks/ --no-motion-filter -o slds.json   # the paper's plain path only");
  app.add_option("--model", *kind,
                 "dpds (the paper's model), slds, brand (voice puppetry, MLPG), hmm (mean face per phone), arhmm")
      ->required();
  app.add_option("tracks", options->inputs, "Frame-labelled *.track.csv files, or folders of them")->required();
  app.add_option("-o,--output", options->output, "Model file to write (.json)")->required();
  auto* fps_option = app.add_option("--fps", *fps, "Frame rate of tracks that have no '# fps=' line");
  app.add_option("--audio", *audio, kTrackAudioHelp);
  const auto complete_fit = add_fit_options(app, fit);
  app.add_option("--threads", fit.threads, "Threads (default: all cores; results do not depend on it)");
  return [options, kind, fps, fps_option, audio, complete_fit]() {
    options->kind = dynamics::parse_kind(*kind);
    if (!audio->empty()) options->audio = track_audio(*audio);
    if (fps_option->count() > 0) options->fps = FrameRate::parse(*fps);
    complete_fit();
    dynamics::train_model(*options);
  };
}

const bool registered = register_command("train", setup);

}  // namespace
}  // namespace lipmotion::cli
