// lipmotion aligner evaluate CORPUS… --aligner MODEL: word-boundary accuracy against time-aligned
// references (GRID .align …), phone error rate of recognition, speed.
#include <cstdio>

#include "align/tasks.hpp"
#include "align_options.hpp"
#include "command.hpp"
#include "pronunciation_options.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::EvaluateTask>();
  app.add_option("corpus", task->corpus.roots, "Folders of media files (searched recursively) or media files")
      ->required();
  app.add_option("--transcripts", task->corpus.transcripts,
                 "Folder with the reference alignments (GRID ID.align, .json …)");
  app.add_option("--split", task->corpus.split, "File of `ID ROLE` lines selecting utterances (with --role)");
  app.add_option("--role", task->corpus.role, "Role to evaluate from --split, e.g. test");
  add_pronunciation_options(app, task->pronunciation);
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aligner", task->model, SpeakerModel::aligner, "Aligner model");
  app.add_flag("!--no-recognition", task->recognize, "Skip phone recognition");
  app.add_option("--lm-scale", task->recognition.language_model_scale, "Phone bigram weight in recognition")
      ->capture_default_str();
  app.add_option("--insertion-penalty", task->recognition.phone_insertion_log_penalty,
                 "Log-probability added per recognised phone")
      ->capture_default_str();
  add_align_options(app, task->align);
  app.add_option("--report", task->report, "JSON file with every clip's figures");
  app.add_option("--figure", task->figure,
                 "Figure of the boundary errors, .png or .svg (its gnuplot data and script are written beside it)");
  return [task, models]() {
    models->resolve();
    const std::string summary = align::evaluate_aligner(*task).text();
    std::fwrite(summary.data(), 1, summary.size(), stdout);
  };
}

const bool registered = register_command("aligner evaluate", setup);

}  // namespace
}  // namespace lipmotion::cli
