// lipmotion recognize MEDIA [--aligner MODEL] -o OUT: phone recognition with the speaker's model
// and its phone bigram, when no transcript exists.
#include "align/tasks.hpp"
#include "command.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::RecognizeTask>();
  app.add_option("media", task->media, "Audio or video file")->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aligner", task->model, SpeakerModel::aligner, "Aligner model");
  app.add_option("--lm-scale", task->options.language_model_scale, "Phone bigram weight")->capture_default_str();
  app.add_option("--insertion-penalty", task->options.phone_insertion_log_penalty, "Log-probability added per phone")
      ->capture_default_str();
  app.add_option("--max-score-deviations", task->max_score_deviations,
                 "Refuse recognitions scoring this many standard deviations below the training utterances")
      ->capture_default_str();
  app.add_option("-o,--output", task->output, "Phones: .json, .lab or .TextGrid")->required();
  return [task, models]() {
    models->resolve();
    align::run_recognize(*task);
  };
}

const bool registered = register_command("recognize", setup);

}  // namespace
}  // namespace lipmotion::cli
