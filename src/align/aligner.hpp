// Forced alignment of a transcript to an utterance's features, and phone recognition, with the
// checks that keep a bad result from passing as a good one: a transcript that cannot fit the
// audio, audio with no speech where the words should be, and a score far below the speaker's
// training scores are errors.
#pragma once

#include <string>
#include <vector>

#include "align/acoustic_model.hpp"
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
  void validate() const;
};

// An utterance's features with the time base they came from.
struct Utterance {
  RowMatrix features;         // frames x D, as the model's feature configuration makes them
  double frame_shift = 0.01;  // seconds
  double duration = 0.0;      // of the audio, seconds
};

class Aligner {
 public:
  explicit Aligner(AcousticModel model);
  const AcousticModel& model() const { return model_; }

  // Throws Error when the transcript is empty or cannot fit, the audio shows no speech, or the
  // score is implausibly low. The alignment's `score` is the mean log-likelihood per frame.
  // `speech_margin`, when given, receives the margin the check used (also when it fails).
  Alignment align(const Utterance& utterance, const std::vector<std::string>& words,
                  const std::vector<WordPronunciations>& pronunciations, const AlignOptions& options = {},
                  double* speech_margin = nullptr) const;
  // Phone recognition with the model's phone bigram: `words` is empty.
  Alignment recognize(const Utterance& utterance, const PhoneLoopOptions& options = {}) const;

  // Score below which align() refuses a result.
  double score_threshold(const AlignOptions& options) const;

 private:
  AcousticModel model_;
  StateScorer scorer_;
};

}  // namespace lipmotion::align
