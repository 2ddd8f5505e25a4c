// `lipmotion aligner train`: a speaker's aligner from a transcribed corpus.
#include "align/tasks.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>

#include <fmt/format.h>

#include "align/features.hpp"
#include "align/task_support.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "phonetics/label_io.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;
namespace {

// Aligns every training utterance with the trained model (as `align` would, uncorrected) and
// learns the corrections from the transcripts' own word times.
BoundaryCorrections learn_corrections(const AcousticModel& model, std::span<const phonetics::Alignment> references,
                                      std::span<const TrainingUtterance> utterances, std::span<const double> durations,
                                      double frame_shift, const AlignerTrainTask& task) {
  const Aligner aligner(model);
  AlignOptions options;  // as `align` places boundaries, uncorrected
  options.correct_boundaries = false;
  std::vector<phonetics::Alignment> aligned(references.size());
  std::vector<char> unaligned(references.size(), 0);
  Progress progress("aligning the training utterances", references.size());
  parallel_for(
      references.size(),
      [&](std::size_t i) {
        const Utterance utterance{utterances[i].features, frame_shift, durations[i], utterances[i].digital_silence};
        std::vector<std::string> words;  // the reference's own: it was read above
        for (const phonetics::WordInterval& w : references[i].words) words.push_back(w.word);
        // Without the refusal checks: they are for new audio, the training transcripts are known to be
        // right, and a model from little data would refuse its own training utterances.
        try {
          aligned[i] = aligner.force_align(utterance, words, utterances[i].words, options);
        } catch (const Error&) {
          unaligned[i] = 1;  // left out: an empty alignment matches no reference
        }
        progress.advance();
      },
      task.training.threads);
  const auto left_out = std::count(unaligned.begin(), unaligned.end(), 1);
  if (left_out > 0) warn("{} training utterances could not be aligned and teach no boundary corrections", left_out);
  BoundaryCorrections corrections =
      BoundaryCorrections::learn(aligned, references, frame_shift, task.boundary_corrections);
  info("boundary corrections for {} phone pairs and {} word pairs", corrections.shifts().size(),
       corrections.word_pair_shifts().size());
  return corrections;
}

// The transcripts' own word times, when every one has them (GRID .align, .json, .TextGrid, .lab);
// empty otherwise, naming the first transcript without.
std::vector<phonetics::Alignment> timed_references(std::span<const CorpusEntry> entries) {
  const auto timed = [](const phonetics::Alignment& a) {
    return std::any_of(a.words.begin(), a.words.end(),
                       [](const phonetics::WordInterval& w) { return w.end > w.start; });
  };
  std::vector<phonetics::Alignment> references(entries.size());
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (!is_plain_text_transcript(entries[i].transcript))
      references[i] = phonetics::read_alignment(entries[i].transcript);
    if (!timed(references[i])) {
      info("{} has no word times: no reference times in training, no boundary corrections",
           entries[i].transcript.string());
      return {};
    }
  }
  return references;
}

// Each word's reference span in frames of `frame_shift` seconds (HTK's: frame t covers
// [t, t + 1) x shift).
std::vector<WordFrames> word_frames(const phonetics::Alignment& reference, double frame_shift) {
  std::vector<WordFrames> frames;
  for (const phonetics::WordInterval& w : reference.words)
    frames.push_back(
        {static_cast<int>(std::lround(w.start / frame_shift)), static_cast<int>(std::lround(w.end / frame_shift))});
  return frames;
}

}  // namespace

void AlignerTrainTask::validate() const {
  corpus.validate();
  training.validate();
  boundary_corrections.validate();
  if (!(posterior_boundary_scale >= 0.0 && posterior_boundary_scale <= 1.0))
    throw UsageError("the posterior boundary scale must be 0 to 1");
  if (output.empty()) throw UsageError("no output model given (-o)");
}

void train_aligner(const AlignerTrainTask& task) {
  task.validate();
  std::optional<LoadedModel> prior;  // to adapt
  if (!task.adapt_from.empty()) {
    if (!task.feature_config.empty() || !task.cepstral_mean_normalisation)
      throw UsageError("--adapt-from keeps the prior model's features: no --config or --no-cmn");
    prior = load_model(task.adapt_from);
  }
  audio::MfccOptions features = prior ? prior->features : default_feature_options(task.cepstral_mean_normalisation);
  if (!task.feature_config.empty()) audio::read_htk_config(task.feature_config, features);
  features.validate();
  const std::vector<CorpusEntry> entries = find_corpus(task.corpus);
  std::vector<fs::path> inputs;
  for (const CorpusEntry& e : entries) inputs.insert(inputs.end(), {e.media, e.transcript});
  ensure_not_an_input(task.output, inputs);

  std::vector<std::vector<std::string>> transcripts;
  std::vector<std::string> corpus_words;
  for (const CorpusEntry& entry : entries) {
    transcripts.push_back(transcript_words(entry.transcript));
    corpus_words.insert(corpus_words.end(), transcripts.back().begin(), transcripts.back().end());
  }
  phonetics::Lexicon lexicon = load_lexicon(task.pronunciation.lexicons);
  if (task.pronunciation.guess) phonetics::add_guesses(lexicon, corpus_words, task.pronunciation.guess);
  // Every unknown word of the corpus in one message, so that one --lexicon file can fix them all.
  if (const std::vector<std::string> unknown = phonetics::unknown_words(lexicon, corpus_words); !unknown.empty()) {
    std::string list;
    for (const std::string& w : unknown) list += (list.empty() ? "" : ", ") + w;
    throw Error("unknown words in the transcripts: " + list + " (add them with --lexicon FILE)",
                task.corpus.roots.front());
  }
  std::vector<TrainingUtterance> utterances(entries.size());
  for (std::size_t i = 0; i < entries.size(); ++i) {
    utterances[i].id = entries[i].id;
    utterances[i].words = pronounce_words(lexicon, transcripts[i]);
  }
  // Decided before the audio is read, so that a usage error costs nothing.
  const double frame_shift = features.target_rate * 1e-7;
  const std::vector<phonetics::Alignment> references = timed_references(entries);
  std::optional<AcousticModel> donor;  // of the corrections, for transcripts without times
  if (!task.boundary_corrections_from.empty()) {
    if (!references.empty()) throw UsageError("--boundary-corrections-from is for transcripts without word times");
    donor = load_model(task.boundary_corrections_from).model;
    if (donor->boundary_corrections.shifts().empty())
      throw Error("the model has no boundary corrections", task.boundary_corrections_from);
  }
  TrainingOptions training = task.training;
  training.reference_times.enabled =
      task.reference_times == Choice::yes || (task.reference_times == Choice::automatic && !references.empty());
  training.word_hmms.enabled =
      task.word_hmms == Choice::yes || (task.word_hmms == Choice::automatic && training.reference_times.enabled);
  if (training.reference_times.enabled) {
    if (references.empty())
      throw Error("reference times need word times in every transcript", task.corpus.roots.front());
    for (std::size_t i = 0; i < entries.size(); ++i)
      utterances[i].word_frames = word_frames(references[i], frame_shift);
  }
  std::vector<double> durations(entries.size());
  {
    Progress progress("reading corpus", entries.size());
    parallel_for(
        entries.size(),
        [&](std::size_t i) {
          Utterance utterance = load_utterance(entries[i].media, features);
          utterances[i].features = std::move(utterance.features);
          utterances[i].digital_silence = std::move(utterance.digital_silence);
          durations[i] = utterance.duration;
          progress.advance();
        },
        task.training.threads);
  }
  info("training on {} utterances{}{}{}", utterances.size(),
       training.reference_times.enabled ? ", within their reference times" : "",
       training.word_hmms.enabled ? ", with word HMMs" : "", prior ? ", adapted from " + task.adapt_from.string() : "");
  // The first passes are the slow ones (the longest graphs per frame): their progress is shown.
  const int first_passes =
      prior ? training.adaptation.mllr_iterations + training.adaptation.iterations : training.flat_start_iterations;
  Progress progress("training", static_cast<std::size_t>(first_passes));
  const TrainingProgress report_pass = [&](int pass, int passes, int mixtures, double per_frame) {
    info("pass {}/{}: {} mixture component{}, log-likelihood {:.3f} per frame", pass, passes, mixtures,
         mixtures == 1 ? "" : "s", per_frame);
    if (pass <= first_passes) progress.advance();
  };
  AcousticModel model = prior ? adapt_acoustic_model(prior->model, utterances, training, report_pass)
                              : train_acoustic_model(utterances, training, to_htk_config(features), report_pass);
  info(
      "alignments are judged by utterances that score {:.3f} +- {:.3f} per frame (lowest {:.3f}), {:.3f} +- {:.3f} "
      "below "
      "free phone recognition (most {:.3f})",
      model.scores.mean, model.scores.stddev, model.scores.minimum, model.mismatches.mean, model.mismatches.stddev,
      model.mismatches.maximum);
  for (const std::vector<std::string>& transcript : transcripts)
    for (const std::string& word : transcript) {
      const std::vector<phonetics::Pronunciation>& variants = *lexicon.find(word);
      model.pronunciations[to_lower(word)] = WordPronunciations(variants.begin(), variants.end());
    }
  // Set before the corrections are learnt: they correct the posterior boundaries.
  model.posterior_boundary_scale = task.posterior_boundary_scale;
  if (task.learn_boundary_corrections && !references.empty())
    model.boundary_corrections = learn_corrections(model, references, utterances, durations, frame_shift, task);
  if (prior && references.empty() && !donor && task.learn_boundary_corrections) {
    // Adapted, the phone HMMs keep the prior's bias of where a word starts and ends.
    model.boundary_corrections = prior->model.boundary_corrections;
    if (!model.boundary_corrections.empty())
      info("boundary corrections for {} phone pairs and {} word pairs from {}",
           model.boundary_corrections.shifts().size(), model.boundary_corrections.word_pair_shifts().size(),
           task.adapt_from.string());
  }
  if (donor) {
    // The corrections undo that model's own bias, which depends on how it was trained.
    if (donor->feature_config != model.feature_config || !donor->word_hmms.empty())
      warn("{}: its boundary corrections were learnt {}: they may not fit this model",
           task.boundary_corrections_from.string(),
           donor->word_hmms.empty() ? "with other features" : "with word HMMs");
    model.boundary_corrections = donor->boundary_corrections;
    info("boundary corrections for {} phone pairs and {} word pairs from {}",
         model.boundary_corrections.shifts().size(), model.boundary_corrections.word_pair_shifts().size(),
         task.boundary_corrections_from.string());
  }
  model.save(task.output);
}

}  // namespace lipmotion::align
