// The speaker's acoustic model (the paper's HMM): one left-to-right HMM per phone of the 41, with
// diagonal-covariance Gaussian-mixture states, plus HTK's short pause `sp` (one state tied to the
// middle state of SIL, skippable), and optionally whole-word HMMs for the speaker's frequent
// pronunciations (each state belonging to one phone of the word, so phone boundaries still come out). Transition
// matrices follow HTK's convention: state 0 is the non-emitting entry, 1..S the emitting states, S+1 the non-emitting
// exit.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "align/boundary_corrections.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::align {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The shape of the phone HMMs (SIL always has three states, sp one).
struct Topology {
  int states_per_phone = 3;
  bool phone_skips = false;  // a phone may jump over its middle state (1 -> 3)
};
// HMM indices: 0..40 are the phones of the phone set, then sp.
inline constexpr int kShortPauseHmm = static_cast<int>(phonetics::kPhoneCount);
inline constexpr int kHmmCount = kShortPauseHmm + 1;
// Rows and columns of the phone bigram: the phones, then the sentence boundary (<s> as a row,
// </s> as a column).
inline constexpr int kBigramSize = static_cast<int>(phonetics::kPhoneCount) + 1;
inline constexpr int kSentenceBoundary = static_cast<int>(phonetics::kPhoneCount);

// A diagonal-covariance Gaussian mixture over D-dimensional feature vectors.
struct DiagonalGmm {
  Eigen::VectorXd weights;  // K, summing to 1
  RowMatrix means;          // K x D
  RowMatrix variances;      // K x D, each above the model's variance floor

  Eigen::Index components() const { return weights.size(); }
  Eigen::Index dim() const { return means.cols(); }
  // log p(x), by log-sum-exp over the components (reference implementation, not the hot path).
  double log_likelihood(const Eigen::Ref<const Eigen::VectorXd>& x) const;
};

struct PhoneHmm {
  std::vector<int> states;      // S emitting states, indices into AcousticModel::states
  Eigen::MatrixXd transitions;  // (S+2) x (S+2) probabilities; rows 0..S sum to 1
  int emitting() const { return static_cast<int>(states.size()); }
};

// A whole-word HMM (as GRID's own HTK alignments used): left to right without skips,
// `states_per_phone` emitting states for each phone of `pronunciation`, its own states (not tied
// to the phone HMMs'). It models one phone sequence as this speaker says it, so it serves every
// word spelt with that sequence (homophones share it).
struct WordHmm {
  std::vector<phonetics::PhoneId> pronunciation;
  int states_per_phone = 2;
  PhoneHmm hmm;  // states_per_phone x pronunciation.size() emitting states
  phonetics::PhoneId phone_of_state(int emitting_state) const {
    return pronunciation[emitting_state / states_per_phone];
  }
};

// The distribution of a per-utterance figure over the training utterances, kept in the model so
// that alignments of new audio can be judged against the speaker's own figures.
struct ScoreStatistics {
  double mean = 0.0;
  double stddev = 0.0;
  double minimum = 0.0;
  double maximum = 0.0;
  std::size_t count = 0;
  static ScoreStatistics of(const std::vector<double>& values);
};

class AcousticModel {
 public:
  // The feature extraction the model was trained with, as HTK configuration text (NAME = VALUE
  // lines; TARGETKIND's _Z is the per-utterance cepstral mean normalisation).
  std::string feature_config;

  std::vector<DiagonalGmm> states;
  std::array<PhoneHmm, kHmmCount> hmms;
  Eigen::VectorXd variance_floor;  // D
  // log P(next phone | previous phone) over kBigramSize x kBigramSize (see kSentenceBoundary);
  // -inf for phones never seen in training, which phone recognition then leaves out.
  Eigen::MatrixXd phone_bigram;
  // Per utterance of the speaker: its alignment's mean acoustic log-likelihood per frame, and how
  // far that falls below free phone recognition's (the mismatch); measured on held-out training
  // utterances (HeldOutOptions) or, in older models and with --held-out-folds 0, on the training
  // utterances themselves.
  ScoreStatistics scores;
  ScoreStatistics mismatches;
  // The local mismatch (align::local_mismatch) of the same utterances; count 0 in models older
  // than file version 5, which have no local check.
  ScoreStatistics local_mismatches;
  // The local mismatch of held-out utterances aligned to another held-out utterance's transcript
  // (a wrong transcript of the same speaker's kind of sentence): how far wrong words fall, so that
  // the local check can leave room below them (Aligner::local_mismatch_threshold). Count 0 in
  // models older than file version 7 and in models judged by their own training utterances.
  ScoreStatistics wrong_local_mismatches;
  // The pronunciations of the training transcripts' words (lower case), so that aligning the
  // speaker's own vocabulary needs no dictionary: the same variants as in training.
  std::map<std::string, std::vector<std::vector<phonetics::PhoneId>>> pronunciations;
  // Sorted by pronunciation, no two alike. HMM index kHmmCount + i is word_hmms[i].
  std::vector<WordHmm> word_hmms;
  // Learnt from reference alignments of the training utterances when they had times
  // (by `aligner train`, unless --no-boundary-corrections); empty otherwise.
  BoundaryCorrections boundary_corrections;
  // When positive, word boundaries are put at the medians of their forward-backward posteriors
  // over the sentence HMM with the acoustic log-likelihoods scaled by this (flattening the
  // posteriors so that they weigh the paths near the best one); the corrections above were
  // learnt on those boundaries. 0: the Viterbi path's boundaries.
  double posterior_boundary_scale = 0.0;

  Eigen::Index dim() const { return variance_floor.size(); }
  int hmm_count() const { return kHmmCount + static_cast<int>(word_hmms.size()); }
  // Phone HMMs (and sp) below kHmmCount, then the word HMMs.
  const PhoneHmm& hmm(int index) const { return index < kHmmCount ? hmms[index] : word_hmms[index - kHmmCount].hmm; }
  PhoneHmm& hmm(int index) { return index < kHmmCount ? hmms[index] : word_hmms[index - kHmmCount].hmm; }
  // The HMM index of the word HMM for `pronunciation`, or -1 when there is none.
  int find_word_hmm(std::span<const phonetics::PhoneId> pronunciation) const;

  // The HTK-style prototype with every state a single Gaussian (mean, variance) and the usual
  // starting transitions (self loop 0.6; SIL with the extra skip 1->3 and back 3->1 transitions;
  // sp entered with probability 0.7, skipped with 0.3). Untrained phone bigram: uniform.
  static AcousticModel prototype(const Eigen::VectorXd& mean, const Eigen::VectorXd& variance,
                                 const Eigen::VectorXd& variance_floor, const Topology& topology = {});

  // Throws Error (naming `file`) unless every part is consistent and finite.
  void validate(const std::filesystem::path& file = {}) const;

  // Version 4 (with word HMMs, boundary corrections and the posterior boundary scale); load() also
  // reads versions 1 to 3.
  void save(const std::filesystem::path& path) const;  // atomically
  static AcousticModel load(const std::filesystem::path& path);
};

}  // namespace lipmotion::align
