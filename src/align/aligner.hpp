// Forced alignment of a transcript to an utterance's features, and phone recognition, with the
// checks that keep a bad result from passing as a good one: a transcript that cannot fit the
// audio, audio with no speech where the words should be, and a score far below the speaker's
// training scores are errors.
#pragma once

#include <string>
#include <vector>

#include "align/acoustic_model.hpp"
#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/trainer.hpp"
#include "phonetics/alignment.hpp"

namespace lipmotion::align {

struct AlignOptions {
  SentenceGraphOptions graph;
  // An alignment whose score (mean log-likelihood per frame) is more than this many standard
  // deviations below the mean of the model's training utterances is refused.
  double max_score_deviations = 8.0;
  // Frames aligned to words must be explained better by their phones than by silence, on
  // average by at least this much log-likelihood per frame; otherwise there is no speech there.
  double min_speech_margin = 1.0;
  // The forced alignment's acoustic log-likelihood per frame may fall below that of free phone
  // recognition of the same audio by at most the larger of `min_mismatch_threshold` and the
  // model's mean mismatch (AcousticModel::mismatches) + `max_mismatch_deviations` standard deviations.
  // How far right and wrong transcripts fall on GRID s1: docs/experiments/aligner.md, "A new voice".
  double min_mismatch_threshold = 1.0;
  double max_mismatch_deviations = 6.0;
  // The local mismatch (local_mismatch: the stretch of kLocalMismatchSeconds that falls furthest
  // below) may be at most the larger of a floor (8 per frame) and the model's held-out mean + this
  // many standard deviations (AcousticModel::local_mismatches; models without them have no local
  // check).
  // Chosen on dev clips (docs/experiments/aligner.md, "The mismatch check at 20 clips").
  double max_local_mismatch_deviations = 2.0;
  // When the model knows how far wrong transcripts fall (AcousticModel::wrong_local_mismatches),
  // the local threshold rises to their held-out mean less this many standard deviations if that
  // is higher: a right transcript is refused only where the wrong ones begin (docs/experiments/
  // aligner.md, "Room below the wrong transcripts").
  double wrong_local_mismatch_deviations = 2.0;
  // Move the word boundaries by the model's boundary corrections, when it has any.
  bool correct_boundaries = true;
  // Put the word boundaries at the medians of their posteriors when the model says so
  // (AcousticModel::posterior_boundary_scale), before the corrections.
  bool posterior_boundaries = true;
  void validate() const;
  bool operator==(const AlignOptions&) const = default;
};

// The lowest plausible score (mean acoustic log-likelihood per frame) for `model`'s speaker: its
// training utterances' mean less `max_score_deviations` standard deviations (at least 1).
double score_threshold(const AcousticModel& model, double max_score_deviations);

// The figures behind align()'s checks, per frame.
struct AlignmentChecks {
  double speech_margin = 0.0;
  // Forced alignment on the phone HMMs, as free recognition runs (a model's word HMMs fit any
  // sentence of the corpus's words better than the phones do, wrong ones too): mean acoustic
  // log-likelihood.
  double score = 0.0;
  double recognition_score = 0.0;  // free phone recognition, the same
  double local_mismatch = 0.0;     // align::local_mismatch of the two paths
  double mismatch() const { return recognition_score - score; }
};

// An utterance's features with the time base they came from.
struct Utterance {
  RowMatrix features;         // frames x D, as the model's feature configuration makes them
  double frame_shift = 0.01;  // seconds
  double duration = 0.0;      // of the audio, seconds
  // Per frame, whether it is digital silence (MfccExtractor::digital_silence); empty: none is.
  // Such frames are no evidence for any state, and the scores and checks leave them out.
  std::vector<bool> digital_silence;
};

class Aligner {
 public:
  explicit Aligner(AcousticModel model);
  const AcousticModel& model() const { return model_; }

  // Throws Error when the transcript is empty or cannot fit, the audio shows no speech (or is
  // digital silence throughout), the score is implausibly low, or free phone recognition
  // explains the audio much better. The alignment's `score` is the mean log-likelihood per frame
  // with sound. `checks`, when given, receives the figures the checks used (also when one fails).
  phonetics::Alignment align(const Utterance& utterance, const std::vector<std::string>& words,
                             const std::vector<WordPronunciations>& pronunciations, const AlignOptions& options = {},
                             AlignmentChecks* checks = nullptr) const;
  // The transcript's best path without the refusal checks (and so without free phone
  // recognition), its word boundaries placed as `options` say (posteriors, corrections; its
  // thresholds are not used): for utterances whose transcripts are known to be right, as
  // training's. Error only when the transcript is empty or cannot fit the audio.
  phonetics::Alignment force_align(const Utterance& utterance, const std::vector<std::string>& words,
                                   const std::vector<WordPronunciations>& pronunciations,
                                   const AlignOptions& options = {}) const;
  // Phone recognition with the model's phone bigram: `words` is empty.
  phonetics::Alignment recognize(const Utterance& utterance, const PhoneLoopOptions& options = {}) const;

  // Score below which, and mismatch above which, align() refuses a result.
  double score_threshold(const AlignOptions& options) const;
  double mismatch_threshold(const AlignOptions& options) const;
  double local_mismatch_threshold(const AlignOptions& options) const;  // infinite: no local check

 private:
  Decoding recognize_decoding(const Utterance& utterance, const PhoneLoopOptions& options) const;
  // The transcript's sentence graph, its emissions and its best path.
  struct TranscriptDecoding {
    HmmGraph graph;
    Emissions emissions;
    Decoding decoding;
  };
  TranscriptDecoding decode_transcript(const Utterance& utterance, const std::vector<std::string>& words,
                                       const std::vector<WordPronunciations>& pronunciations,
                                       const SentenceGraphOptions& graph) const;
  // The path of `forced`'s transcript on the phone HMMs alone (its own when it used none).
  Decoding phone_hmm_decoding(const Utterance& utterance, const std::vector<WordPronunciations>& pronunciations,
                              const SentenceGraphOptions& graph, const TranscriptDecoding& forced) const;
  // The posterior medians and the corrections, as `options` ask (uses up `forced`'s emissions).
  void place_boundaries(phonetics::Alignment& alignment, TranscriptDecoding& forced, std::size_t words,
                        const AlignOptions& options, double frame_shift) const;

  AcousticModel model_;
  StateScorer scorer_;
  HmmGraph phone_loop_;  // with default PhoneLoopOptions, for the mismatch check
};

}  // namespace lipmotion::align
