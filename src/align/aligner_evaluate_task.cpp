// `lipmotion aligner evaluate`: an aligner's word boundaries against time-aligned references,
// and its phone recognition's error rate.
#include "align/tasks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "align/boundary_figure.hpp"
#include "align/features.hpp"
#include "align/task_support.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "phonetics/label_io.hpp"

namespace lipmotion::align {
namespace {

// The two boundary tolerances the summary reports, in seconds.
constexpr double kCloseBoundary = 0.020;
constexpr double kNearBoundary = 0.040;

// Whether a boundary error (seconds, either sign) is within `tolerance`. A hair of slack: times
// are multiples of 10 ms read from text, so 20 ms must count as 20 ms.
bool within(double error, double tolerance) { return std::abs(error) <= tolerance + 1e-9; }

// Errors [start 1, end 1, start 2, …] of each clip's n words grouped by boundary kind. Junctions
// after word kMaxJunction and later share one group, so long sentences keep the table short.
std::vector<BoundaryStatistics> boundary_statistics(const std::vector<std::vector<double>>& clip_errors) {
  constexpr std::size_t kMaxJunction = 9;
  std::vector<std::vector<double>> groups(kMaxJunction + 2);  // first start, junctions 1.., last end
  for (const std::vector<double>& errors : clip_errors) {
    if (errors.empty()) continue;
    groups.front().push_back(errors.front());
    groups.back().push_back(errors.back());
    for (std::size_t i = 1; i + 1 < errors.size(); ++i)
      groups[std::min((i + 1) / 2, kMaxJunction)].push_back(errors[i]);
  }
  std::vector<BoundaryStatistics> out;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<double>& errors = groups[g];
    if (errors.empty()) continue;
    BoundaryStatistics b;
    b.name = g == 0                   ? std::string("first word start")
             : g + 1 == groups.size() ? std::string("last word end")
             : g == kMaxJunction      ? fmt::format("after word {}+", g)
                                      : fmt::format("after word {}", g);
    b.count = errors.size();
    for (double e : errors) {
      b.mean_error += e;
      b.mean_abs_error += std::abs(e);
      if (within(e, kCloseBoundary)) b.within_20ms += 1.0;
    }
    const auto n = static_cast<double>(errors.size());
    b.mean_error /= n, b.mean_abs_error /= n, b.within_20ms /= n;
    std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
    b.median_error = errors[errors.size() / 2];
    out.push_back(std::move(b));
  }
  return out;
}

// One clip's alignment against its reference, or why it failed.
struct ClipResult {
  bool aligned = false;
  std::string error;
  std::vector<double> boundary_errors;  // hypothesis - reference: each word's start, then end
  std::size_t phone_errors = 0, reference_phones = 0;
  AlignmentChecks checks;
  double audio = 0.0, seconds = 0.0;
};

// Aligns every clip to its reference's words (and recognises its phones), on both cores.
std::vector<ClipResult> align_clips(const EvaluateTask& task, const std::vector<CorpusEntry>& entries,
                                    const LoadedModel& loaded, PronunciationSource& lexicon, const Aligner& aligner) {
  std::vector<ClipResult> results(entries.size());
  Progress progress("evaluating", entries.size());
  parallel_for(
      entries.size(),
      [&](std::size_t i) {
        ClipResult& r = results[i];
        const phonetics::Alignment reference = phonetics::read_alignment(entries[i].transcript);
        std::vector<std::string> words;
        for (const phonetics::WordInterval& w : reference.words) words.push_back(w.word);
        const auto pronunciations = lexicon.pronounce(words);
        try {
          const auto start = std::chrono::steady_clock::now();
          const Utterance utterance = load_utterance(entries[i].media, loaded.features);
          const phonetics::Alignment hypothesis =
              aligner.align(utterance, words, pronunciations, task.align, &r.checks);
          r.seconds = seconds_since(start);
          r.audio = utterance.duration;
          r.aligned = true;
          for (std::size_t w = 0; w < words.size(); ++w) {
            r.boundary_errors.push_back(hypothesis.words[w].start - reference.words[w].start);
            r.boundary_errors.push_back(hypothesis.words[w].end - reference.words[w].end);
          }
          if (task.recognize) {
            const std::vector<phonetics::PhoneId> truth = speech_phones(hypothesis);
            r.phone_errors =
                phonetics::phone_edit_distance(truth, speech_phones(aligner.recognize(utterance, task.recognition)));
            r.reference_phones = truth.size();
          }
        } catch (const std::exception& e) {
          r.error = describe(e);
        }
        progress.advance();
      },
      0);
  return results;
}

// The clips' figures summed up, each clip's into `clips` (the report's per_clip), each refusal
// warned about.
EvaluationSummary summarise_clips(const std::vector<CorpusEntry>& entries, const std::vector<ClipResult>& results,
                                  nlohmann::json& clips, std::vector<std::vector<double>>& clip_errors) {
  EvaluationSummary s;
  s.clips = entries.size();
  std::size_t phone_errors = 0, reference_phones = 0;
  double error_sum = 0.0, score_sum = 0.0;
  s.min_score = s.min_speech_margin = std::numeric_limits<double>::infinity();
  s.max_mismatch = s.max_local_mismatch = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const ClipResult& r = results[i];
    clip_errors.push_back(r.boundary_errors);
    nlohmann::json clip = {{"id", entries[i].id}, {"aligned", r.aligned}};
    if (!r.aligned) {
      warn("{}: {}", entries[i].id, r.error);
      clip["error"] = r.error;
      // The figures of a refusal: what the checks saw (0 when the clip failed before them).
      clip.update({{"mismatch", r.checks.mismatch()}, {"local_mismatch", r.checks.local_mismatch}});
      clips.push_back(clip);
      continue;
    }
    ++s.aligned;
    for (const double signed_error : r.boundary_errors) {
      ++s.boundaries;
      error_sum += std::abs(signed_error);
      if (within(signed_error, kCloseBoundary)) s.within_20ms += 1.0;
      if (within(signed_error, kNearBoundary)) s.within_40ms += 1.0;
    }
    phone_errors += r.phone_errors;
    reference_phones += r.reference_phones;
    score_sum += r.checks.score;
    s.min_score = std::min(s.min_score, r.checks.score);
    s.min_speech_margin = std::min(s.min_speech_margin, r.checks.speech_margin);
    s.max_mismatch = std::max(s.max_mismatch, r.checks.mismatch());
    // A clip with no stretch of sound enough has no local figure (NaN): it adds nothing here.
    if (std::isfinite(r.checks.local_mismatch))
      s.max_local_mismatch = std::max(s.max_local_mismatch, r.checks.local_mismatch);
    s.audio_seconds += r.audio;
    s.align_seconds += r.seconds;
    clip.update({{"score", r.checks.score},
                 {"speech_margin", r.checks.speech_margin},
                 {"mismatch", r.checks.mismatch()},
                 {"local_mismatch", r.checks.local_mismatch},
                 {"boundary_errors", r.boundary_errors},
                 {"phone_errors", r.phone_errors},
                 {"reference_phones", r.reference_phones}});
    clips.push_back(clip);
  }
  if (s.boundaries > 0) {
    s.within_20ms /= static_cast<double>(s.boundaries);
    s.within_40ms /= static_cast<double>(s.boundaries);
    s.mean_abs_error = error_sum / static_cast<double>(s.boundaries);
  }
  if (reference_phones > 0)
    s.phone_error_rate = static_cast<double>(phone_errors) / static_cast<double>(reference_phones);
  if (s.aligned > 0) s.mean_score = score_sum / static_cast<double>(s.aligned);
  s.by_boundary = boundary_statistics(clip_errors);
  for (const double figure : {s.within_20ms, s.within_40ms, s.mean_abs_error, s.phone_error_rate.value_or(0.0),
                              s.min_score, s.mean_score, s.min_speech_margin, s.max_mismatch})
    if (!std::isfinite(figure))
      throw Error("the evaluation's figures are not all finite: a clip's scores are not numbers");
  return s;
}

void write_report(const EvaluationSummary& s, const nlohmann::json& clips, const std::filesystem::path& report) {
  const nlohmann::json json = {
      {"clips", s.clips},
      {"aligned", s.aligned},
      {"boundaries", s.boundaries},
      {"within_20ms", s.within_20ms},
      {"within_40ms", s.within_40ms},
      {"mean_abs_error", s.mean_abs_error},
      {"phone_error_rate", s.phone_error_rate ? nlohmann::json(*s.phone_error_rate) : nlohmann::json()},
      {"refused_above",
       {{"mismatch", s.mismatch_threshold},
        {"local_mismatch",
         std::isfinite(s.local_mismatch_threshold) ? nlohmann::json(s.local_mismatch_threshold) : nlohmann::json()}}},
      {"per_clip", clips}};
  write_text_atomically(report, json.dump(1) + "\n");
}

}  // namespace

void EvaluateTask::validate() const {
  corpus.validate();
  align.validate();
  recognition.validate();
  if (!report.empty()) ensure_not_an_input(report, {model_or_default(model)});
  if (!figure.empty() && figure.extension() != ".png" && figure.extension() != ".svg")
    throw UsageError("--figure must name a .png or .svg file", figure);
}

std::string EvaluationSummary::text() const {
  std::string table;
  for (const BoundaryStatistics& b : by_boundary)
    table += fmt::format(
        "  {:<18} {:>4}  {:5.1f}% within 20 ms, error mean {:+5.1f} median {:+5.1f} |mean| {:4.1f} ms\n", b.name,
        b.count, 100.0 * b.within_20ms, 1000.0 * b.mean_error, 1000.0 * b.median_error, 1000.0 * b.mean_abs_error);
  return table.empty() ? headline() : headline() + "by boundary (error = aligned - reference)\n" + table;
}

std::string EvaluationSummary::headline() const {
  return fmt::format(
      "clips aligned        {}/{}\n"
      "word boundaries      {}\n"
      "within 20 ms         {:.1f}%\n"
      "within 40 ms         {:.1f}%\n"
      "mean |error|         {:.1f} ms\n"
      "phone error rate     {}\n"
      "scores               lowest {:.2f}, mean {:.2f} per frame; lowest speech margin {:.2f}; "
      "largest mismatch {:.2f} (refused above {:.2f}), largest local mismatch {} (refused above {})\n"
      "speed                {:.0f}x real time ({:.1f} s of audio in {:.2f} s, features included)\n",
      aligned, clips, boundaries, 100.0 * within_20ms, 100.0 * within_40ms, 1000.0 * mean_abs_error,
      phone_error_rate ? fmt::format("{:.1f}%", 100.0 * *phone_error_rate) : std::string("not measured"), min_score,
      mean_score, min_speech_margin, max_mismatch, mismatch_threshold,
      std::isfinite(max_local_mismatch) ? fmt::format("{:.2f}", max_local_mismatch) : std::string("none"),
      std::isfinite(local_mismatch_threshold) ? fmt::format("{:.2f}", local_mismatch_threshold)
                                              : std::string("no local check"),
      audio_seconds / std::max(align_seconds, 1e-9), audio_seconds, align_seconds);
}

EvaluationSummary evaluate_aligner(const EvaluateTask& task) {
  task.validate();
  const std::vector<CorpusEntry> entries = find_corpus(task.corpus);
  const LoadedModel loaded = load_model(model_or_default(task.model));
  PronunciationSource lexicon(loaded.model, task.pronunciation);
  const Aligner aligner(loaded.model);
  const std::vector<ClipResult> results = align_clips(task, entries, loaded, lexicon, aligner);
  // An evaluation of nothing has no figures to give: one error instead of a warning per clip.
  if (std::none_of(results.begin(), results.end(), [](const ClipResult& r) { return r.aligned; }))
    throw Error(fmt::format("the aligner aligned none of the {} clips (the first, {}: {})", entries.size(),
                            entries.front().id, results.front().error));
  nlohmann::json clips = nlohmann::json::array();
  std::vector<std::vector<double>> clip_errors;
  EvaluationSummary s = summarise_clips(entries, results, clips, clip_errors);
  s.mismatch_threshold = aligner.mismatch_threshold(task.align);
  s.local_mismatch_threshold = aligner.local_mismatch_threshold(task.align);
  if (!task.report.empty()) write_report(s, clips, task.report);
  if (!task.figure.empty()) write_boundary_figure(clip_errors, task.figure);
  return s;
}

}  // namespace lipmotion::align
