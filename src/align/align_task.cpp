// `lipmotion align`: one clip's words aligned to its speech, or a whole corpus's.
#include "align/tasks.hpp"

#include <fmt/format.h>

#include "align/features.hpp"
#include "align/task_support.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "phonetics/label_io.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;

void TranscriptSource::validate() const {
  if (text.empty() == file.empty()) throw UsageError("give the words either with --text or with --transcript");
}

namespace {

std::vector<std::string> words_of(const TranscriptSource& source) {
  source.validate();
  return source.file.empty() ? phonetics::normalize_words(source.text) : transcript_words(source.file);
}

}  // namespace

void AlignRequest::validate() const {
  transcript.validate();
  options.validate();
  if (media.empty()) throw UsageError("no media file given");
}

AlignedSpeech align_speech(const AlignRequest& request) {
  request.validate();
  const std::vector<std::string> words = words_of(request.transcript);
  if (words.empty()) throw Error("the transcript has no words", request.transcript.file);
  LoadedModel loaded = load_model(model_or_default(request.model));
  const std::vector<WordPronunciations> pronunciations =
      PronunciationSource(loaded.model, request.transcript.pronunciation).pronounce(words);
  const Aligner aligner(std::move(loaded.model));
  const AlignedSpeech result =
      align_media(aligner, loaded.features, request.media, words, pronunciations, request.options);
  info(
      "{}: score {:.3f} per frame (refused below {:.3f}), {:.3f} below free phone recognition (refused above "
      "{:.2f}), {:.3f} where furthest below (refused above {:.2f}), speech/silence margin {:.2f}",
      request.media.string(), *result.alignment.score, aligner.score_threshold(request.options),
      result.checks.mismatch(), aligner.mismatch_threshold(request.options), result.checks.local_mismatch,
      aligner.local_mismatch_threshold(request.options), result.checks.speech_margin);
  return result;
}

void AlignTask::validate() const {
  AlignRequest::validate();
  check_output(output, {media, model_or_default(model), transcript.file});
}

phonetics::Alignment run_align(const AlignTask& task) {
  task.validate();
  phonetics::Alignment alignment = align_speech(task).alignment;
  phonetics::write_alignment(task.output, alignment);
  return alignment;
}

void AlignCorpusTask::validate() const {
  corpus.validate();
  options.validate();
  if (output_dir.empty()) throw UsageError("no output folder given (-o)");
  const auto parsed = phonetics::alignment_format_for(fs::path("x." + format));
  if (!parsed || !phonetics::can_write(*parsed))
    throw UsageError("--format must be json, lab or TextGrid, not '" + format + "'");
}

CorpusAlignmentSummary align_corpus(const AlignCorpusTask& task) {
  task.validate();
  const std::vector<CorpusEntry> entries = find_corpus(task.corpus);
  const fs::path model_path = model_or_default(task.model);
  std::vector<fs::path> outputs;
  for (const CorpusEntry& entry : entries) {
    outputs.push_back(task.output_dir / (entry.id + "." + task.format));
    ensure_not_an_input(outputs.back(), {entry.media, entry.transcript, model_path});
  }
  const LoadedModel loaded = load_model(model_path);
  PronunciationSource lexicon(loaded.model, task.pronunciation);
  const Aligner aligner(loaded.model);
  ensure_directory(task.output_dir);

  std::vector<std::string> errors(entries.size());
  std::vector<double> durations(entries.size(), 0.0);
  Progress progress("aligning", entries.size());
  parallel_for(
      entries.size(),
      [&](std::size_t i) {
        try {
          const std::vector<std::string> words = transcript_words(entries[i].transcript);
          if (words.empty()) throw Error("the transcript has no words", entries[i].transcript);
          const phonetics::Alignment alignment =
              align_media(aligner, loaded.features, entries[i].media, words, lexicon.pronounce(words), task.options)
                  .alignment;
          phonetics::write_alignment(outputs[i], alignment);
          durations[i] = alignment.duration;
        } catch (const std::exception& e) {
          errors[i] = describe(e);
        }
        progress.advance();
      },
      0);

  CorpusAlignmentSummary summary;
  summary.clips = entries.size();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (!errors[i].empty()) {
      warn("{}: {}", entries[i].id, errors[i]);
      summary.failures.push_back({entries[i].id, errors[i]});
      continue;
    }
    ++summary.aligned;
    summary.audio_seconds += durations[i];
  }
  return summary;
}

}  // namespace lipmotion::align
