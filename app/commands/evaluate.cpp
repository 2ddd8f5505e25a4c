// lipmotion evaluate TRACKS… --models dpds,slds,brand,hmm --folds 10 -o REPORT_DIR: the paper's
// evaluation (section 4, Figure 4), cross-validation split by sequences (docs/EVALUATION.md).
#include <cstdint>
#include <memory>
#include <string>

#include "audio_option.hpp"
#include "command.hpp"
#include "core/error.hpp"
#include "core/frame_rate.hpp"
#include "core/text.hpp"
#include "eval/evaluation.hpp"
#include "fit_options.hpp"
#include "generation_option.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<eval::EvaluateOptions>();
  auto models = std::make_shared<std::string>("dpds,slds,brand,hmm");
  auto fps = std::make_shared<std::string>();
  auto folds = std::make_shared<std::size_t>(eval::kDefaultFolds);
  auto seed = std::make_shared<std::uint64_t>(eval::kDefaultSeed);
  auto split_file = std::make_shared<std::filesystem::path>();
  auto no_figures = std::make_shared<bool>(false);
  auto audio = std::make_shared<std::vector<std::filesystem::path>>();
  app.footer(
      "Examples:\n"
      "  lipmotion evaluate data/grid_s1/tracks --folds 10 -o report\n"
      "  lipmotion evaluate TRACKS --split data/grid_s1/SPLIT.tsv --models dpds,slds --aam models/grid_s1/face.aam -o "
      "report\n"
      "  lipmotion evaluate TRACKS --split data/grid_s1/SPLIT.tsv --audio ../shared/data/grid_s1/video -o report   # "
      "audio-conditioned\n"
      "  lipmotion evaluate TRACKS --split data/grid_s1/SPLIT.tsv --plain -o report   # the paper's plain path");
  app.add_option("tracks", options->inputs, "Frame-labelled *.track.csv files, or folders of them (one per sequence)")
      ->required();
  app.add_option("--models", *models, "Comma-separated models to compare: dpds, slds, brand, hmm, arhmm")
      ->capture_default_str();
  auto* folds_option =
      app.add_option("--folds", *folds, "Number of cross-validation folds, split by sequences")->capture_default_str();
  auto* seed_option =
      app.add_option("--seed", *seed, "Seed of the shuffle that deals the sequences into folds")->capture_default_str();
  auto* split_option =
      app.add_option(
             "--split", *split_file,
             "A fixed train/test split instead of folds: lines 'ID train' or 'ID test' (as data/grid_s1/SPLIT.tsv)")
          ->excludes(folds_option)
          ->excludes(seed_option);
  app.add_option("-o,--output", options->output, "Report folder (report.json, summary.csv, report.md, figures)")
      ->required();
  auto* fps_option = app.add_option("--fps", *fps, "Frame rate of tracks that have no '# fps=' line");
  app.add_option("--audio", *audio, kTrackAudioHelp);
  const auto finish_fit = add_fit_options(app, options->fit);
  app.add_option("--threads", options->threads, "Threads (default: all cores; results do not depend on it)");
  app.add_flag("--no-figures", *no_figures, "Write the numeric report only (no gnuplot)");
  add_generation_option(app, options->generation);
  app.add_flag("!--no-discriminator", options->discriminator,
               "Skip the real-vs-generated discriminator (the perceptual proxy beside the errors)");
  // The mouth openings need the face model the tracks were made with: only when one is named.
  auto face_models = ModelOptions::add_to(app);
  auto* aam_option = face_models->add(app, "--aam", options->face_model, SpeakerModel::face,
                                      "Face model of the tracks: also measure the mouth openings at open vowels, "
                                      "bilabials and silence");
  return [=]() {
    if (aam_option->count() > 0 || !face_models->speaker().empty()) face_models->resolve();
    options->models.clear();
    for (const std::string_view name : split(*models, ',')) options->models.push_back(dynamics::parse_kind(trim(name)));
    if (folds_option->count() > 0) options->folds = *folds;
    if (seed_option->count() > 0) options->seed = *seed;
    if (split_option->count() > 0) options->split = *split_file;
    if (fps_option->count() > 0) options->fps = FrameRate::parse(*fps);
    options->figures = !*no_figures;
    if (!audio->empty()) options->audio = track_audio(*audio);
    finish_fit();
    eval::evaluate(*options);
  };
}

const bool registered = register_command("evaluate", setup);

}  // namespace
}  // namespace lipmotion::cli
