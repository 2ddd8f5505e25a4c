// lipmotion generate --model MODEL.json (--labels F.lab | --alignment F.json | --track F.track.csv)
// --fps F [--sample --seed N] -o OUT.track.csv: face features for a phone sequence (docs/DYNAMICS.md, "Generation").
#include <memory>
#include <string>

#include "audio_option.hpp"
#include "command.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/tasks.hpp"
#include "export_options.hpp"
#include "generation_option.hpp"
#include "max_duration_option.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<dynamics::GenerateOptions>();
  auto labels = std::make_shared<std::filesystem::path>();
  auto alignment = std::make_shared<std::filesystem::path>();
  auto track = std::make_shared<std::filesystem::path>();
  auto fps = std::make_shared<std::string>();
  auto seed = std::make_shared<std::uint64_t>(0);
  auto audio = std::make_shared<std::filesystem::path>();
  app.footer(
      "Examples:\n"
      "  lipmotion generate --model dpds --alignment data/grid_s1/alignments/bbie9s.json --fps 25 -o bbie9s.track.csv\n"
      "  lipmotion generate --model dpds --alignment data/grid_s1/alignments/bbie9s.json --fps 25 \\\n"
      "      --audio data/grid_s1/video/bbie9s.mpg -o bbie9s.track.csv   # corrected by its sound\n"
      "  lipmotion generate --model dpds --track data/grid_s1/tracks/bbie9s.track.csv --plain -o plain.track.csv");
  auto models = ModelOptions::add_to(app);
  models->add(app, "--model", options->model, SpeakerModel::dynamics,
              "Dynamics model: a file from lipmotion train, or a kind (dpds, slds …) of the speaker's");
  auto* labels_option = app.add_option("--labels", *labels, "HTK label file (.lab) of the phones");
  auto* alignment_option = app.add_option("--alignment", *alignment, "Alignment (.json, or .TextGrid) of the phones");
  auto* track_option = app.add_option("--track", *track, "A *.track.csv: only its phone column and fps are used");
  auto* fps_option =
      app.add_option("--fps", *fps, "Frame rate of the output (25, 30000/1001, 29.97 …); from --track by default");
  auto* audio_option = app.add_option(
      "--audio", *audio,
      "The recorded speech of the phones (any file FFmpeg reads): the model's audio conditioning corrects the path "
      "(when the model has one)");
  app.add_flag("--sample", options->sample, "A draw from the model instead of the most likely trajectory");
  add_generation_option(app, options->generation);
  auto* seed_option = app.add_option("--seed", *seed,
                                     "Random seed for --sample (default 0) or for the residual process (default 2014)");
  app.add_option("-o,--output", options->output, "Output track (.track.csv)")->required();
  auto exports = std::make_shared<exports::ExportRequest>();
  auto aam = std::make_shared<std::filesystem::path>();
  add_export_options(app, *exports, aam.get());
  add_max_duration_option(app, options->max_duration);
  return [=]() {
    models->resolve();
    if (labels_option->count() > 0) options->labels = *labels;
    if (alignment_option->count() > 0) options->alignment = *alignment;
    if (track_option->count() > 0) options->track = *track;
    if (fps_option->count() > 0) options->fps = FrameRate::parse(*fps);
    if (seed_option->count() > 0) options->seed = *seed;
    if (audio_option->count() > 0) options->audio = speech_audio(*audio);
    const std::filesystem::path timed_labels = options->labels.value_or(options->alignment.value_or(""));
    exports::ExportSession exported(*exports, *aam, models->speaker(),
                                    {options->model, timed_labels, options->track.value_or("")});
    dynamics::generate_track(*options);
    exported.write_generated_file(options->output, timed_labels);
  };
}

const bool registered = register_command("generate", setup);

}  // namespace
}  // namespace lipmotion::cli
