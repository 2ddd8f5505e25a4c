// The work behind `lipmotion aligner train`, `align`, `recognize` and `aligner evaluate`: option
// structs with their checks, and the calls that do the work, so that the CLI only binds options.
// One source file per command (aligner_train_task.cpp, align_task.cpp, recognize_task.cpp,
// aligner_evaluate_task.cpp), what they share in task_support.hpp.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "align/aligner.hpp"
#include "align/corpus.hpp"
#include "align/trainer.hpp"
#include "audio/mfcc_options.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion::align {

// The version of what training and aligning make of the same recordings and options: raised
// whenever a change (the lexicon, the features, the training or the decoder) changes the models
// or the alignments, so that caches keyed on it redo them.
inline constexpr int kAlignerAlgorithmVersion = 5;

// The default speaker's aligner (core/speaker_locator.hpp), the default --aligner.
std::filesystem::path default_aligner_path();

// An aligner model file with its feature configuration, checked to give the model's dimensions
// (Error naming the file otherwise).
struct LoadedModel {
  AcousticModel model;
  audio::MfccOptions features;
};
LoadedModel load_model(const std::filesystem::path& path);

// Where the words' pronunciations come from: the model's own lexicon (its training words) or
// CMUdict, with the --lexicon files over it; a word none has gets `guess`'s pronunciation, with
// a warning, or is an error when there is no guesser.
struct PronunciationOptions {
  std::vector<std::filesystem::path> lexicons;  // extra pronunciations (--lexicon)
  phonetics::PronunciationGuesser guess;        // none: unknown words are an error
};

// An option that is on by default when the corpus allows it.
enum class Choice { automatic, yes, no };

struct AlignerTrainTask {
  CorpusOptions corpus;
  PronunciationOptions pronunciation;
  std::filesystem::path feature_config;     // optional HTK config file over the defaults
  bool cepstral_mean_normalisation = true;  // TARGETKIND _Z
  TrainingOptions training;  // its reference_times.enabled and word_hmms.enabled are set by the two below
  // Confine each word to the transcript's own times in training (TrainingOptions::reference_times):
  // automatic when every transcript has word times.
  Choice reference_times = Choice::automatic;
  // Whole-word HMMs (TrainingOptions::word_hmms): automatic with reference times, where they help;
  // trained freely they hurt (docs/experiments/aligner.md, "Training within the reference times
  // (shipped)").
  Choice word_hmms = Choice::automatic;
  // When every transcript has word times (GRID .align, .json, .TextGrid, .lab): after training,
  // align every training utterance and learn per phone pair how the model's word boundaries
  // differ from the transcripts' (BoundaryCorrections), to correct new alignments.
  bool learn_boundary_corrections = true;
  BoundaryCorrectionOptions boundary_corrections;
  // For transcripts without word times: the boundary corrections of this (freely trained) model of
  // another voice, whose references had the convention wanted (docs/experiments/aligner.md, "A new
  // voice").
  std::filesystem::path boundary_corrections_from;
  // A prior speaker's model to MAP-adapt to the corpus (adapt_acoustic_model, options in
  // training.adaptation) instead of training from a flat start: its phone HMMs, topology, mixtures
  // and features (feature_config must then be empty and cepstral_mean_normalisation true). For
  // transcripts without word times the model keeps the prior's boundary corrections (unless
  // learn_boundary_corrections is false or boundary_corrections_from names others).
  std::filesystem::path adapt_from;
  // AcousticModel::posterior_boundary_scale of the trained model (0: Viterbi boundaries); chosen
  // on two dev folds of the GRID s1 'train' clips (docs/experiments/aligner.md).
  double posterior_boundary_scale = 0.05;
  std::filesystem::path output;
  void validate() const;
};
void train_aligner(const AlignerTrainTask& task);

// Where the words come from: text on the command line, or a transcript file (.txt, or any
// alignment file's words).
struct TranscriptSource {
  std::string text;
  std::filesystem::path file;
  PronunciationOptions pronunciation;
  void validate() const;
};

// What to align, shared by `align` (which writes the result) and `animate` (which uses it).
struct AlignRequest {
  std::filesystem::path media;
  TranscriptSource transcript;
  std::filesystem::path model;  // default_aligner_path() when empty
  AlignOptions options;
  void validate() const;
};

// A forced alignment with the figures its refusal checks used.
struct AlignedSpeech {
  phonetics::Alignment alignment;  // `audio` is the media's file name, `score` is set
  AlignmentChecks checks;
};
// Aligns without writing anything. Error naming the media when the aligner refuses the result
// (no speech where the words should be, a score far below the speaker's, a transcript that
// does not fit).
AlignedSpeech align_speech(const AlignRequest& request);

struct AlignTask : AlignRequest {
  std::filesystem::path output;
  void validate() const;  // the request's checks and the output's
};
// align_speech(), then the alignment written to `output`.
phonetics::Alignment run_align(const AlignTask& task);

// `align` over a whole corpus in one process: the model and lexicon loaded once, the clips
// aligned on both cores, each written to `output_dir`/ID.`format`.
struct AlignCorpusTask {
  CorpusOptions corpus;  // each media file's transcript: ID.txt, or any alignment's words
  PronunciationOptions pronunciation;
  std::filesystem::path model;  // default_aligner_path() when empty
  AlignOptions options;
  std::filesystem::path output_dir;
  std::string format = "json";  // json, lab or TextGrid
  void validate() const;
};
struct ClipFailure {
  std::string id, cause;
};
struct CorpusAlignmentSummary {
  std::size_t clips = 0, aligned = 0;
  std::vector<ClipFailure> failures;  // in ID order
  double audio_seconds = 0.0;         // of the aligned clips
};
// Aligns every clip it can and writes it; a clip the aligner refuses (or cannot read) is a
// warning and a line of `failures`, not the end of the run.
CorpusAlignmentSummary align_corpus(const AlignCorpusTask& task);

struct RecognizeRequest {
  std::filesystem::path media;
  std::filesystem::path model;  // default_aligner_path() when empty
  PhoneLoopOptions options;
  // Recognition scoring this many standard deviations below the model's training utterances is
  // refused, as align() refuses alignments (another speaker, not speech); so is audio that is
  // digital silence throughout.
  double max_score_deviations = AlignOptions{}.max_score_deviations;
  void validate() const;
};
// Phone recognition without writing anything: phones only, no words, `score` set. Error naming
// the media when the score is implausibly low.
phonetics::Alignment recognize_speech(const RecognizeRequest& request);

struct RecognizeTask : RecognizeRequest {
  std::filesystem::path output;
  void validate() const;
};
// recognize_speech(), then the phones written to `output`.
phonetics::Alignment run_recognize(const RecognizeTask& task);

struct EvaluateTask {
  CorpusOptions corpus;  // transcripts must be time-aligned references (GRID .align, .json …)
  PronunciationOptions pronunciation;
  std::filesystem::path model;
  AlignOptions align;
  PhoneLoopOptions recognition;
  bool recognize = true;         // also measure the phone error rate
  std::filesystem::path report;  // optional JSON with every clip's figures
  std::filesystem::path figure;  // optional .png/.svg of the boundary errors (boundary_figure.hpp)
  void validate() const;
};

// Boundary errors of one kind: the first word's start, the last word's end, or the junction after
// word k (its end and the next word's start).
struct BoundaryStatistics {
  std::string name;
  std::size_t count = 0;
  double within_20ms = 0.0;  // fraction of `count`
  double mean_error = 0.0;   // signed, hypothesis - reference, seconds
  double median_error = 0.0;
  double mean_abs_error = 0.0;
};

struct EvaluationSummary {
  std::size_t clips = 0;
  std::size_t aligned = 0;
  std::size_t boundaries = 0;  // word starts and ends compared
  double within_20ms = 0.0;    // fractions of `boundaries`
  double within_40ms = 0.0;
  double mean_abs_error = 0.0;             // seconds
  std::optional<double> phone_error_rate;  // none without recognition
  double audio_seconds = 0.0;
  double align_seconds = 0.0;  // feature extraction and alignment, summed over clips
  double min_score = 0.0, mean_score = 0.0, min_speech_margin = 0.0, max_mismatch = 0.0, max_local_mismatch = 0.0;
  // What the aligner refuses above (Aligner::mismatch_threshold, local_mismatch_threshold; the
  // local one infinite for models without a local check), beside the largest figures accepted
  // (max_local_mismatch -inf when no aligned clip had a local figure).
  double mismatch_threshold = 0.0, local_mismatch_threshold = 0.0;
  std::vector<BoundaryStatistics> by_boundary;  // first start, junctions in order, last end
  std::string text() const;                     // the human-readable summary, with the boundary table
  std::string headline() const;                 // the summary's overall figures
};
EvaluationSummary evaluate_aligner(const EvaluateTask& task);

}  // namespace lipmotion::align
