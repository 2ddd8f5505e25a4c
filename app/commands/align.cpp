// lipmotion align MEDIA (--text "…" | --transcript FILE) [--aligner MODEL] -o OUT: forced
// alignment of words and phones to the audio of any media file; given folders, several files or
// --transcripts, a whole corpus in one run, each clip written to the -o folder.
#include <cstdio>

#include <fmt/format.h>

#include "align/tasks.hpp"
#include "command.hpp"
#include "speaker_option.hpp"
#include "pronunciation_options.hpp"
#include "core/error.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::AlignTask>();
  auto corpus = std::make_shared<align::AlignCorpusTask>();
  app.footer(
      "One clip: MEDIA with --text or --transcript, -o an alignment file (.json, .lab or .TextGrid).\n"
      "A corpus: folders of media files (searched recursively) or several files, each with its transcript\n"
      "(ID.txt, or an alignment's words: .align .json .TextGrid .lab) beside it or in --transcripts DIR;\n"
      "-o is then a folder receiving ID.json (or --format lab / TextGrid). The model is loaded once and\n"
      "both cores align; a clip the aligner refuses is reported and the others are still written.");
  app.add_option("media", corpus->corpus.roots, "Audio or video file, or folders / several files of a corpus")->required();
  auto* text = app.add_option("--text", task->transcript.text, "The words spoken");
  auto* file = app.add_option("--transcript", task->transcript.file, "Transcript: .txt, or an alignment's words (.align …)");
  text->excludes(file);
  auto* transcripts = app.add_option("--transcripts", corpus->corpus.transcripts,
                                     "Corpus: folder searched for each clip's transcript (ID.txt, ID.align …)");
  auto* split = app.add_option("--split", corpus->corpus.split, "Corpus: file of `ID ROLE` lines selecting clips (with --role)");
  auto* role = app.add_option("--role", corpus->corpus.role, "Corpus: the role to align from --split, e.g. test");
  auto* format = app.add_option("--format", corpus->format, "Corpus: output format, json, lab or TextGrid")->capture_default_str();
  for (CLI::Option* corpus_only : {transcripts, split, role, format}) {
    corpus_only->excludes(text);
    corpus_only->excludes(file);
  }
  add_pronunciation_options(app, task->transcript.pronunciation);
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aligner", task->model, SpeakerModel::aligner, "Aligner model");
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
  app.add_option("-o,--output", task->output, "Alignment: .json, .lab or .TextGrid (a folder for a corpus)")->required();
  return [=]() {
    models->resolve();
    const auto& roots = corpus->corpus.roots;
    const bool one_clip = roots.size() == 1 && !std::filesystem::is_directory(roots.front()) && corpus->corpus.transcripts.empty() &&
                          corpus->corpus.split.empty() && format->count() == 0;
    if (one_clip) {
      task->media = roots.front();
      align::run_align(*task);
      return;
    }
    if (!task->transcript.text.empty() || !task->transcript.file.empty())
      throw UsageError("--text and --transcript take one media file; a corpus has a transcript per clip (--transcripts)");
    corpus->pronunciation = task->transcript.pronunciation;
    corpus->model = task->model;
    corpus->options = task->options;
    corpus->output_dir = task->output;
    const align::CorpusAlignmentSummary summary = align::align_corpus(*corpus);
    std::fputs(fmt::format("aligned {} of {} clips ({:.1f} s of audio) into {}\n", summary.aligned, summary.clips,
                           summary.audio_seconds, corpus->output_dir.string())
                   .c_str(),
               stdout);
    if (!summary.failures.empty()) {
      std::string ids;
      for (std::size_t i = 0; i < summary.failures.size() && i < 5; ++i) ids += (i ? ", " : "") + summary.failures[i].id;
      if (summary.failures.size() > 5) ids += ", …";
      throw Error(fmt::format("{} of {} clips could not be aligned ({}: the warnings above say why)", summary.failures.size(),
                              summary.clips, ids));
    }
  };
}

const bool registered = register_command({"align", "Align a transcript's words and phones to speech", 21, setup});

}  // namespace
}  // namespace lipmotion::cli
