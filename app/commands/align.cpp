// lipmotion align MEDIA (--text "…" | --transcript FILE) [--aligner MODEL] -o OUT: forced
// alignment of words and phones to the audio of any media file; given folders, several files or
// --transcripts, a whole corpus in one run, each clip written to the -o folder.
#include <fmt/format.h>

#include "align/tasks.hpp"
#include "align_options.hpp"
#include "command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "pronunciation_options.hpp"
#include "speaker_option.hpp"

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
  app.add_option("media", corpus->corpus.roots, "Audio or video file, or folders / several files of a corpus")
      ->required();
  auto* text = app.add_option("--text", task->transcript.text, "The words spoken");
  auto* file =
      app.add_option("--transcript", task->transcript.file, "Transcript: .txt, or an alignment's words (.align …)");
  text->excludes(file);
  auto* transcripts = app.add_option("--transcripts", corpus->corpus.transcripts,
                                     "Corpus: folder searched for each clip's transcript (ID.txt, ID.align …)");
  auto* split =
      app.add_option("--split", corpus->corpus.split, "Corpus: file of `ID ROLE` lines selecting clips (with --role)");
  auto* role = app.add_option("--role", corpus->corpus.role, "Corpus: the role to align from --split, e.g. test");
  auto* format =
      app.add_option("--format", corpus->format, "Corpus: output format, json, lab or TextGrid")->capture_default_str();
  for (CLI::Option* corpus_only : {transcripts, split, role, format}) {
    corpus_only->excludes(text);
    corpus_only->excludes(file);
  }
  add_pronunciation_options(app, task->transcript.pronunciation);
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aligner", task->model, SpeakerModel::aligner, "Aligner model");
  add_align_options(app, task->options);
  app.add_option("-o,--output", task->output, "Alignment: .json, .lab or .TextGrid (a folder for a corpus)")
      ->required();
  return [=]() {
    models->resolve();
    const auto& roots = corpus->corpus.roots;
    const bool one_clip = roots.size() == 1 && !std::filesystem::is_directory(roots.front()) &&
                          corpus->corpus.transcripts.empty() && corpus->corpus.split.empty() && format->count() == 0;
    if (one_clip) {
      task->media = roots.front();
      align::run_align(*task);
      return;
    }
    if (!task->transcript.text.empty() || !task->transcript.file.empty())
      throw UsageError(
          "--text and --transcript take one media file; a corpus has a transcript per clip (--transcripts)");
    corpus->pronunciation = task->transcript.pronunciation;
    corpus->model = task->model;
    corpus->options = task->options;
    corpus->output_dir = task->output;
    const align::CorpusAlignmentSummary summary = align::align_corpus(*corpus);
    summarise("aligned {} of {} clips ({:.1f} s of audio) into {}", summary.aligned, summary.clips,
              summary.audio_seconds, corpus->output_dir.string());
    if (!summary.failures.empty()) {
      std::string ids;
      for (std::size_t i = 0; i < summary.failures.size() && i < 5; ++i)
        ids += (i ? ", " : "") + summary.failures[i].id;
      if (summary.failures.size() > 5) ids += ", …";
      throw Error(fmt::format("{} of {} clips could not be aligned ({}: the warnings above say why)",
                              summary.failures.size(), summary.clips, ids));
    }
  };
}

const bool registered = register_command("align", setup);

}  // namespace
}  // namespace lipmotion::cli
