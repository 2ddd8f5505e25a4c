#include "align/aligner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "align/boundary_refinement.hpp"
#include "align/decoder.hpp"
#include "align/hmm_algorithms.hpp"
#include "core/error.hpp"

namespace lipmotion::align {
namespace {

// Reads the decoded segments back as times: each phone from its first frame's start to its last
// frame's end, the last one to the end of the audio; neighbouring silences (sp beside SIL) merge.
phonetics::Alignment to_alignment(const Decoding& decoding, const Utterance& utterance,
                                  const std::vector<std::string>& words) {
  phonetics::Alignment alignment;
  alignment.duration = utterance.duration;
  alignment.score = decoding.score();
  const auto time_of = [&](int frame) { return std::min(frame * utterance.frame_shift, utterance.duration); };
  int current_word = -1;
  for (const DecodedSegment& decoded : decoding.segments) {
    phonetics::PhoneInterval phone{decoded.segment.phone, time_of(decoded.first_frame), time_of(decoded.end_frame)};
    if (&decoded == &decoding.segments.back()) phone.end = std::max(phone.end, utterance.duration);
    if (!alignment.phones.empty() && phone.phone == phonetics::kSilence &&
        alignment.phones.back().phone == phonetics::kSilence)
      alignment.phones.back().end = phone.end;
    else
      alignment.phones.push_back(phone);
    const int word = decoded.segment.word;
    if (word < 0) continue;
    if (word != current_word) {
      current_word = word;
      alignment.words.push_back(
          phonetics::WordInterval{words.at(static_cast<std::size_t>(word)), phone.start, phone.end, {}});
    }
    alignment.words.back().end = phone.end;
    alignment.words.back().phones.push_back(phone);
  }
  return alignment;
}

// The words that the decoding puts mostly (at least half their frames) on digital silence: nothing
// can have been said there.
std::vector<std::string> words_in_digital_silence(const Decoding& decoding, const std::vector<bool>& digital_silence,
                                                  const std::vector<std::string>& words) {
  std::vector<std::string> unsounded;
  if (digital_silence.empty()) return unsounded;
  std::vector<int> frames(words.size(), 0), silent(words.size(), 0);
  for (const DecodedSegment& decoded : decoding.segments) {
    if (decoded.segment.word < 0) continue;
    const auto w = static_cast<std::size_t>(decoded.segment.word);
    frames[w] += decoded.end_frame - decoded.first_frame;
    silent[w] += static_cast<int>(
        std::count(digital_silence.begin() + decoded.first_frame, digital_silence.begin() + decoded.end_frame, true));
  }
  for (std::size_t w = 0; w < words.size(); ++w)
    if (2 * silent[w] >= frames[w]) unsounded.push_back(words[w]);
  return unsounded;
}

void check_utterance(const AcousticModel& model, const Utterance& utterance) {
  if (utterance.features.cols() != model.dim())
    throw Error(fmt::format("features have {} dimensions, the aligner model expects {}", utterance.features.cols(),
                            model.dim()));
  if (utterance.features.rows() == 0) throw Error("the audio is too short for a single analysis frame");
  if (!utterance.digital_silence.empty() &&
      std::find(utterance.digital_silence.begin(), utterance.digital_silence.end(), false) ==
          utterance.digital_silence.end())
    throw Error("no speech: the audio is digital silence throughout (every sample is zero)");
}

}  // namespace

void AlignOptions::validate() const {
  if (!(max_score_deviations > 0.0 && max_score_deviations <= 1e6))
    throw UsageError("score deviations must be positive");
  if (!std::isfinite(min_speech_margin)) throw UsageError("minimum speech margin must be a number");
  if (!(min_mismatch_threshold > 0.0 && min_mismatch_threshold < 1e6))
    throw UsageError("mismatch threshold must be positive");
  if (!(max_mismatch_deviations > 0.0 && max_mismatch_deviations < 1e6))
    throw UsageError("mismatch deviations must be positive");
  if (!(max_local_mismatch_deviations > 0.0 && max_local_mismatch_deviations < 1e6))
    throw UsageError("local mismatch deviations must be positive");
  if (!(wrong_local_mismatch_deviations >= 0.0 && wrong_local_mismatch_deviations < 1e6))
    throw UsageError("wrong transcripts' local mismatch deviations must be 0 or more");
}

Aligner::Aligner(AcousticModel model)
    : model_(std::move(model)), scorer_(model_), phone_loop_(build_phone_loop(model_)) {}

double score_threshold(const AcousticModel& model, double max_score_deviations) {
  // A floor on the spread keeps a model trained on a handful of near-identical clips usable.
  const double spread = std::max(model.scores.stddev, 1.0);
  return model.scores.mean - max_score_deviations * spread;
}

double Aligner::score_threshold(const AlignOptions& options) const {
  return align::score_threshold(model_, options.max_score_deviations);
}

double Aligner::mismatch_threshold(const AlignOptions& options) const {
  return std::max(options.min_mismatch_threshold,
                  model_.mismatches.mean + options.max_mismatch_deviations * model_.mismatches.stddev);
}

// The local mismatch threshold's floor: a model from more clips than HeldOutOptions::max_corpus is
// judged by its training clips' own figures, a narrow spread, and GRID s1's 320-clip model puts
// some of its own training clips just below this floor (docs/experiments/aligner.md, "The mismatch
// check at 20 clips").
constexpr double kMinLocalMismatchThreshold = 8.0;

double Aligner::local_mismatch_threshold(const AlignOptions& options) const {
  if (model_.local_mismatches.count == 0) return std::numeric_limits<double>::infinity();  // older models: no check
  const double right =
      model_.local_mismatches.mean + options.max_local_mismatch_deviations * model_.local_mismatches.stddev;
  const ScoreStatistics& wrong_figures = model_.wrong_local_mismatches;
  const double wrong = wrong_figures.count >= 2
                           ? wrong_figures.mean - options.wrong_local_mismatch_deviations * wrong_figures.stddev
                           : -std::numeric_limits<double>::infinity();
  return std::max({kMinLocalMismatchThreshold, right, wrong});
}

Aligner::TranscriptDecoding Aligner::decode_transcript(const Utterance& utterance,
                                                       const std::vector<std::string>& words,
                                                       const std::vector<WordPronunciations>& pronunciations,
                                                       const SentenceGraphOptions& graph_options) const {
  if (words.empty()) throw Error("the transcript has no words");
  if (words.size() != pronunciations.size()) throw Error("internal error: words and pronunciations differ in number");
  check_utterance(model_, utterance);
  TranscriptDecoding forced{build_sentence_graph(model_, pronunciations, graph_options), {}, {}};
  const int needed = forced.graph.minimum_frames();
  if (needed > utterance.features.rows())
    throw Error(
        fmt::format("the transcript is too long for the audio: its {} words need at least {:.2f} s of speech, "
                    "the audio lasts {:.2f} s",
                    words.size(), needed * utterance.frame_shift, utterance.duration));
  ViterbiWorkspace workspace;
  compute_emissions(scorer_, forced.graph, utterance.features, forced.emissions, utterance.digital_silence,
                    model_.hmms[phonetics::kSilence].states);
  forced.decoding = decode(forced.graph, forced.emissions, workspace, model_.hmms[phonetics::kSilence].states);
  if (!forced.decoding.found && !utterance.digital_silence.empty()) {
    const auto [first_sound, end_of_sound] = sound_bounds(utterance.digital_silence);
    throw Error(
        fmt::format("the transcript is too long for the audio: its {} words need at least {:.2f} s of speech, "
                    "the audio has sound for only {:.2f} s of its {:.2f} s (the rest is digital silence)",
                    words.size(), needed * utterance.frame_shift,
                    static_cast<double>(end_of_sound - first_sound) * utterance.frame_shift, utterance.duration));
  }
  if (!forced.decoding.found) throw Error("no alignment of the transcript fits the audio");
  return forced;
}

Decoding Aligner::phone_hmm_decoding(const Utterance& utterance, const std::vector<WordPronunciations>& pronunciations,
                                     const SentenceGraphOptions& graph, const TranscriptDecoding& forced) const {
  if (model_.word_hmms.empty() || !graph.word_hmms) return forced.decoding;
  SentenceGraphOptions phones_only = graph;
  phones_only.word_hmms = false;
  Decoding decoding =
      decode_features(scorer_, build_sentence_graph(model_, pronunciations, phones_only), utterance.features,
                      utterance.digital_silence, model_.hmms[phonetics::kSilence].states);
  return decoding.found ? decoding : forced.decoding;
}

void Aligner::place_boundaries(phonetics::Alignment& alignment, TranscriptDecoding& forced, std::size_t words,
                               const AlignOptions& options, double frame_shift) const {
  if (options.posterior_boundaries && model_.posterior_boundary_scale > 0.0) {
    // Emissions are not needed after this: scaled in place.
    forced.emissions.state_log_likelihood *= model_.posterior_boundary_scale;
    ForwardBackwardWorkspace posterior_workspace;
    move_to_posterior_medians(
        alignment,
        word_boundary_posteriors(forced.graph, forced.emissions, static_cast<int>(words), posterior_workspace),
        frame_shift);
  }
  if (options.correct_boundaries) model_.boundary_corrections.apply(alignment, frame_shift);
}

phonetics::Alignment Aligner::force_align(const Utterance& utterance, const std::vector<std::string>& words,
                                          const std::vector<WordPronunciations>& pronunciations,
                                          const AlignOptions& options) const {
  options.validate();
  TranscriptDecoding forced = decode_transcript(utterance, words, pronunciations, options.graph);
  phonetics::Alignment alignment = to_alignment(forced.decoding, utterance, words);
  place_boundaries(alignment, forced, words.size(), options, utterance.frame_shift);
  return alignment;
}

phonetics::Alignment Aligner::align(const Utterance& utterance, const std::vector<std::string>& words,
                                    const std::vector<WordPronunciations>& pronunciations, const AlignOptions& options,
                                    AlignmentChecks* checks) const {
  options.validate();
  TranscriptDecoding forced = decode_transcript(utterance, words, pronunciations, options.graph);
  const Decoding& decoding = forced.decoding;
  const Decoding free = recognize_decoding(utterance, PhoneLoopOptions{});
  const Decoding phones = phone_hmm_decoding(utterance, pronunciations, options.graph, forced);
  AlignmentChecks figures{decoding.speech_margin, phones.score(), free.score(),
                          local_mismatch(free, phones, local_mismatch_window(utterance.frame_shift))};
  if (checks != nullptr) *checks = figures;
  if (!(decoding.speech_margin >= options.min_speech_margin))
    throw Error(
        fmt::format("no speech found where the transcript's words would be (speech/silence margin {:.2f} per "
                    "frame, at least {:.2f} needed): is the audio silent or the wrong file?",
                    decoding.speech_margin, options.min_speech_margin));
  const std::vector<std::string> unsounded = words_in_digital_silence(decoding, utterance.digital_silence, words);
  if (!unsounded.empty())
    throw Error(
        fmt::format("the transcript does not match the audio: aligned to it, {} of its words ('{}') fall where "
                    "the audio is digital silence",
                    unsounded.size(), fmt::join(unsounded, "', '")));
  phonetics::Alignment alignment = to_alignment(decoding, utterance, words);
  const double mismatch_limit = mismatch_threshold(options), local_mismatch_limit = local_mismatch_threshold(options);
  if (figures.mismatch() > mismatch_limit)
    throw Error(
        fmt::format("the transcript does not match the audio: aligned to it, the audio scores {:.2f} per frame "
                    "below free phone recognition (at most {:.2f} allowed)",
                    figures.mismatch(), mismatch_limit));
  if (figures.local_mismatch > local_mismatch_limit)
    throw Error(
        fmt::format("the transcript does not match the audio: aligned to it, a stretch of {:.2f} s scores {:.2f} "
                    "per frame below free phone recognition (at most {:.2f} allowed)",
                    kLocalMismatchSeconds, figures.local_mismatch, local_mismatch_limit));
  if (*alignment.score < score_threshold(options))
    throw Error(
        fmt::format("the alignment is implausible: score {:.2f} per frame, while the model's training "
                    "utterances score {:.2f} +- {:.2f} (the transcript probably does not match the audio)",
                    *alignment.score, model_.scores.mean, model_.scores.stddev));
  // A clip with no stretch of sound enough (digital silence in every one) has no local figure.
  if (std::isfinite(figures.mismatch()) && std::isfinite(figures.local_mismatch))
    alignment.transcript_fit = phonetics::Alignment::TranscriptFit{figures.mismatch(), mismatch_limit,
                                                                   figures.local_mismatch, local_mismatch_limit};
  place_boundaries(alignment, forced, words.size(), options, utterance.frame_shift);
  return alignment;
}

Decoding Aligner::recognize_decoding(const Utterance& utterance, const PhoneLoopOptions& options) const {
  check_utterance(model_, utterance);
  const bool default_loop = options.language_model_scale == PhoneLoopOptions{}.language_model_scale &&
                            options.phone_insertion_log_penalty == PhoneLoopOptions{}.phone_insertion_log_penalty;
  const HmmGraph custom = default_loop ? HmmGraph{} : build_phone_loop(model_, options);
  const HmmGraph& graph = default_loop ? phone_loop_ : custom;
  Decoding decoding = decode_features(scorer_, graph, utterance.features, utterance.digital_silence,
                                      model_.hmms[phonetics::kSilence].states);
  if (!decoding.found) throw Error("the audio is too short for phone recognition");
  return decoding;
}

phonetics::Alignment Aligner::recognize(const Utterance& utterance, const PhoneLoopOptions& options) const {
  return to_alignment(recognize_decoding(utterance, options), utterance, {});
}

}  // namespace lipmotion::align
