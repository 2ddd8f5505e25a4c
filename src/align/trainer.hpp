// Embedded Baum-Welch training of the acoustic model from transcribed utterances (HTK's HCompV +
// HERest + HHEd recipe): flat start from the global mean and variance, re-estimation over each
// sentence's unrolled HMM (pronunciation variants and optional silences included), mixture
// splitting of the heaviest component up to the target size, variance floors.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "align/acoustic_model.hpp"
#include "align/graph.hpp"

namespace lipmotion::align {

// One word's pronunciations (CMUdict variants), each a phone sequence.
using WordPronunciations = std::vector<std::vector<phonetics::PhoneId>>;

// A word's frames in a time-aligned transcript: [first, end).
struct WordFrames {
  int first = 0;
  int end = 0;
};

struct TrainingUtterance {
  std::string id;
  RowMatrix features;                     // frames x D
  std::vector<WordPronunciations> words;  // in spoken order
  // Per frame, whether it is digital silence (empty: none is): such frames teach no state
  // anything (Emissions), they only take time.
  std::vector<bool> digital_silence;
  // Per word, its frames in the transcript's own times (empty: the transcript has none).
  std::vector<WordFrames> word_frames;
  // The frames that are not digital silence.
  RowMatrix sound_features() const;
};

// Whole-word HMMs for the speaker's frequent pronunciations, as HTK word models (GRID's own
// alignments came from such models, 2 states per phone). After the phone HMMs are trained, every
// pronunciation that the training alignments use at least `min_count` times gets its own
// left-to-right HMM of `states_per_phone` states per phone, each state cloned from its phone's
// HMM, then the whole model is re-estimated over the sentence graphs. Everything else (rare and
// unseen words, any other lexicon) keeps using the phone HMMs.
struct WordHmmOptions {
  bool enabled = false;
  int min_count = 10;
  int states_per_phone = 2;
  int iterations = 8;  // re-estimation passes after cloning
  int mixtures = 0;    // components of the word states at the end (0: as the phones'), by splitting
  void validate() const;
};

// Training on time-aligned transcripts (GRID's .align, .json, .TextGrid): every word's states may
// only take the frames of the word's reference span, widened by `tolerance_frames` on each side,
// and silences only the frames outside the words' spans narrowed by as much. The model then learns
// the references' own convention of where a word starts and ends (the breath before a first word,
// a stop's closure) instead of finding one of its own. An utterance whose words cannot fit their
// spans is trained without them.
struct ReferenceTimesOptions {
  bool enabled = false;
  int tolerance_frames = 0;
  void validate() const;
};

// Maximum a posteriori adaptation of a prior speaker's model to a new voice (adapt_acoustic_model;
// Gauvain & Lee 1994, as HTK's HERest -u mvw with MAP): each Gaussian's statistics are mixed with
// its prior parameters weighted as `prior_weight` (tau) frames, so that states the new voice's
// data barely visits stay near the prior and well-observed ones move to the data:
// mean = (tau prior_mean + sum gamma x) / (tau + sum gamma), and likewise the second moments and,
// over a state's components, the weights. The prior's transitions are kept unless `transitions`
// asks for their maximum-likelihood re-estimation: estimated from plain-text transcripts alone,
// the leading silence's transitions learn to swallow the first word's onset, which the prior's
// (learnt from more speech) do not (docs/experiments/aligner.md, "Adapting the transitions").
//
// MAP moves only the Gaussians that see data: with a few dozen clips, rare phones keep the prior
// voice's means. `mllr_iterations` passes of maximum-likelihood linear regression (Leggetter &
// Woodland 1995; HTK's HERest with a global transform) first move every Gaussian towards the new
// voice, and the MAP passes then take the transformed model as their prior. Each regression class
// (all states, or with `mllr_silence_class` SIL/sp and the speech states apart) has one transform
// of the prior's means, mu' = A mu + b = W xi with xi = [1, mu]. With diagonal covariances each
// row w_i of W maximises the EM auxiliary function on its own: G_i w_i = k_i, where
//   G_i = sum_m (gamma_m / sigma2_mi) xi_m xi_m^T,   k_i = sum_m (sum_t gamma_m(t) o_i(t) / sigma2_mi) xi_m
// over the class's Gaussians m (prior means and variances; occupancies gamma_m and first moments
// from the current model's E-step). Each pass re-estimates W from the prior's means under the
// alignments of the previous transform. `mllr_blocks` > 1 makes A block-diagonal in that many equal
// blocks (3: the static, delta and acceleration streams), fewer parameters to estimate. A class
// with fewer frames than its transform has parameters keeps the identity, and a small ridge
// towards the identity keeps every G_i invertible.
struct MapAdaptationOptions {
  double prior_weight = 3.0;  // chosen on dev clips (docs/experiments/aligner.md, "A new voice from few clips")
  bool variances = false;     // adapt the variances too (else the prior's are kept)
  bool weights = false;       // adapt the mixture weights too
  bool transitions = false;   // re-estimate the prior's HMMs' transitions (else they are kept)
  int iterations = 4;         // EM passes, each against the same prior
  // MLLR mean-transform passes before the MAP passes (0: none); chosen on dev clips with the
  // silence class (docs/experiments/aligner.md, "MLLR before MAP").
  int mllr_iterations = 2;
  bool mllr_silence_class = true;  // SIL and sp get a transform of their own
  int mllr_blocks = 1;             // diagonal blocks of A (1: a full matrix); must divide the dimension
  void validate() const;
};

// The statistics that align() judges new audio by (AcousticModel::scores and mismatches), measured
// on utterances the model did not see: the training utterances split into `folds` (utterance i in
// fold i mod folds), each held-out fold aligned and recognised by a model trained as this one on
// the other folds. A model from a few dozen clips fits its training clips far better than new
// clips of the same voice, so their own figures would refuse every new clip. Folds are held out
// in order until `min_utterances` utterances have been measured (or every fold has). A corpus of
// more than `max_corpus` utterances keeps its own figures: a model from that many fits new clips
// about as well as its own, and the held-out spread would only loosen the check.
struct HeldOutOptions {
  int folds = 4;  // below 2: the training utterances' own figures
  int min_utterances = 40;
  int max_corpus = 160;
  void validate() const;
};

struct TrainingOptions {
  int flat_start_iterations = 3;  // single-Gaussian passes from the flat start (HTK tutorial: 3)
  // SIL starts from the first and last frames of every utterance (recordings begin and end in
  // silence), the phones from the global mean and variance: with every state alike, long edge
  // silences would be shared out among the neighbouring phones. 0: a pure flat start.
  int silence_seed_frames = 10;
  // Phone HMM shape. Short words ("at", "in") are often faster than three frames a phone.
  Topology topology{.states_per_phone = 3, .phone_skips = true};
  int max_mixtures = 4;                      // components per state at the end
  int silence_mixtures = 0;                  // cap for the SIL states (0: max_mixtures)
  int iterations_per_split = 4;              // passes after each mixture increase (1 -> 2 -> 4 -> ... -> max)
  double variance_floor_scale = 0.01;        // floor = scale x global variance, per dimension
  double min_state_occupancy = 3.0;          // frames of data a state needs to be re-estimated
  double min_transition_probability = 1e-4;  // keeps every transition of the topology usable
  double bigram_smoothing = 0.5;             // added to every phone-pair count of the phone bigram
  // Training utterances begin and end with silence: required there, the flat start learns what
  // silence is (optional, any phone could soak it up).
  // Between words only HTK's skippable sp (a full SIL there soaks up stop closures).
  SentenceGraphOptions graph{.silence_between_words = false, .optional_edge_silence = false};
  WordHmmOptions word_hmms;
  ReferenceTimesOptions reference_times;
  MapAdaptationOptions adaptation;  // adapt_acoustic_model only
  HeldOutOptions held_out;
  unsigned threads = 0;  // 0: all cores
  void validate() const;
};

// Called after every pass: pass number (1-based), total passes, mixtures, log-likelihood per frame.
using TrainingProgress = std::function<void(int, int, int, double)>;

// Trains from `utterances` (features already computed as `feature_config` says).
// Utterances whose transcript cannot fit their frames are left out with a warning; Error when
// none remains. The result depends only on the inputs, not on the number of threads.
AcousticModel train_acoustic_model(std::span<const TrainingUtterance> utterances, const TrainingOptions& options,
                                   const std::string& feature_config, const TrainingProgress& progress = {});

// The same from a prior speaker's model instead of a flat start: its phone HMMs (its word HMMs
// left out; its topology, mixtures, variance floor and features kept) MAP-adapted to `utterances`
// (options.adaptation), then word HMMs as options.word_hmms say. The flat start's options
// (topology, mixtures, passes, variance floor scale) do not apply. Error when the utterances'
// features have another dimension than the prior's.
AcousticModel adapt_acoustic_model(const AcousticModel& prior, std::span<const TrainingUtterance> utterances,
                                   const TrainingOptions& options, const TrainingProgress& progress = {});

// Statistics of one expectation pass, exposed for tests of EM's monotonicity.
struct PassStatistics {
  double log_likelihood = 0.0;  // summed over the utterances used
  std::size_t frames = 0;
  std::size_t utterances = 0;
};
// What a pass re-estimates. Once word HMMs exist, the phone HMMs keep what the whole corpus taught
// them (rare and unseen words and phone recognition use them; re-estimated only on the few words
// without a word HMM they would forget the rest), and only SIL, sp and the word HMMs learn.
enum class ReestimationScope { everything, word_hmms_and_silence };

// One embedded re-estimation pass: E-step over all utterances, M-step into `model`. Returns the
// statistics of the E-step (the data's log-likelihood under the model before the update).
PassStatistics reestimate(AcousticModel& model, std::span<const TrainingUtterance> utterances,
                          const TrainingOptions& options, ReestimationScope scope = ReestimationScope::everything);

// One MAP adaptation pass (MapAdaptationOptions): E-step over all utterances as reestimate()'s,
// M-step mixing the statistics with `prior`'s Gaussians. `model`'s states must begin with
// `prior`'s, component for component; states beyond them (word HMMs) are re-estimated by maximum
// likelihood.
PassStatistics map_reestimate(AcousticModel& model, const AcousticModel& prior,
                              std::span<const TrainingUtterance> utterances, const TrainingOptions& options,
                              ReestimationScope scope = ReestimationScope::everything);

// One MLLR pass (MapAdaptationOptions): E-step over all utterances under `model`, then each
// regression class's transform of `prior`'s means estimated from its statistics; `model` becomes
// `prior` with the transformed means (its variances, weights and transitions). `model`'s states
// must be `prior`'s, component for component. UsageError when the dimension is not a multiple of
// options.adaptation.mllr_blocks.
PassStatistics mllr_reestimate(AcousticModel& model, const AcousticModel& prior,
                               std::span<const TrainingUtterance> utterances, const TrainingOptions& options);

// Raises every state from `first_state` on to `components` mixture components by splitting the
// heaviest one in two (means moved 0.2 standard deviations apart, weights halved), as HTK's HHEd
// MU does. `silence_components` (when > 0) caps the SIL states (and so sp) instead.
void split_mixtures(AcousticModel& model, int components, int silence_components = 0, std::size_t first_state = 0);

// Adds a word HMM (options.word_hmms) for every pronunciation that the model's best alignments of
// `utterances` use at least options.word_hmms.min_count times, its states cloned from the phone
// HMMs' (state j of K in a phone of S states takes phone state floor((j + 1/2) S / K); the self
// loops keep the phone's expected duration). Returns how many were added.
std::size_t add_word_hmms(AcousticModel& model, std::span<const TrainingUtterance> utterances,
                          const TrainingOptions& options);

}  // namespace lipmotion::align
