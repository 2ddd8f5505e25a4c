// lipmotion align MEDIA (--text "…" | --transcript FILE) [--aligner MODEL] -o OUT: forced
// alignment of words and phones to the audio of any media file.
#include "align/tasks.hpp"
#include "command.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::AlignTask>();
  app.add_option("media", task->media, "Audio or video file")->required();
  auto* text = app.add_option("--text", task->transcript.text, "The words spoken");
  auto* file = app.add_option("--transcript", task->transcript.file, "Transcript: .txt, or an alignment's words (.align …)");
  text->excludes(file);
  app.add_option("--lexicon", task->transcript.lexicons, "Extra pronunciations in CMUdict form (repeatable)");
  app.add_option("--aligner", task->model, "Aligner model (default: the shipped GRID s1 model)");
  app.add_option("--max-score-deviations", task->options.max_score_deviations,
                 "Refuse alignments scoring this many standard deviations below the training utterances")
      ->capture_default_str();
  app.add_option("--mismatch-threshold", task->options.min_mismatch_threshold,
                 "Refuse alignments scoring more than this per frame below free phone recognition (raised to the "
                 "model's training mean + 6 deviations when that is higher)")
      ->capture_default_str();
  app.add_flag("!--no-posterior-boundaries", task->options.posterior_boundaries,
               "Word boundaries from the Viterbi path even when the model puts them at their posterior medians");
  app.add_flag("!--no-boundary-corrections", task->options.correct_boundaries,
               "Leave the word boundaries where the HMMs put them (no corrections learnt in training)");
  app.add_option("-o,--output", task->output, "Alignment: .json, .lab or .TextGrid")->required();
  return [task]() { align::run_align(*task); };
}

const bool registered = register_command({"align", "Align a transcript's words and phones to speech", 21, setup});

}  // namespace
}  // namespace lipmotion::cli
