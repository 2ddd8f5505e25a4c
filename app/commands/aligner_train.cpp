// lipmotion aligner train CORPUS… [--transcripts DIR] [--split FILE --role ROLE] -o MODEL: trains
// a speaker's phone aligner (the paper's HMM) from transcribed recordings.
#include "align/tasks.hpp"
#include "command.hpp"
#include "pronunciation_options.hpp"

namespace lipmotion::cli {
namespace {

// --NAME and --no-NAME for an option that is automatic otherwise.
void add_choice_flags(CLI::App& app, const std::string& name, align::Choice& choice, const std::string& help) {
  auto* on = app.add_flag_callback(
      "--" + name, [&choice] { choice = align::Choice::yes; }, help);
  app.add_flag_callback(
         "--no-" + name, [&choice] { choice = align::Choice::no; }, "Do not: see --" + name)
      ->excludes(on);
}

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::AlignerTrainTask>();
  align::TrainingOptions& t = task->training;
  app.add_option("corpus", task->corpus.roots, "Folders of media files (searched recursively) or media files")
      ->required();
  app.add_option("--transcripts", task->corpus.transcripts,
                 "Folder with the transcripts ID.txt or GRID ID.align (default: beside each media file)");
  app.add_option("--split", task->corpus.split, "File of `ID ROLE` lines selecting utterances (with --role)");
  app.add_option("--role", task->corpus.role, "Role to train on from --split, e.g. train");
  add_pronunciation_options(app, task->pronunciation);
  app.add_option("--config", task->feature_config, "HTK config file changing the MFCC analysis");
  app.add_flag("!--no-cmn", task->cepstral_mean_normalisation, "Keep each utterance's cepstral mean (no _Z)");
  app.add_option("--mixtures", t.max_mixtures, "Gaussian components per state at the end")->capture_default_str();
  app.add_option("--silence-mixtures", t.silence_mixtures, "Gaussian components of the SIL states (0: as --mixtures)")
      ->capture_default_str();
  app.add_option("--flat-iterations", t.flat_start_iterations, "Re-estimation passes with one Gaussian")
      ->capture_default_str();
  app.add_option("--split-iterations", t.iterations_per_split, "Re-estimation passes after each mixture doubling")
      ->capture_default_str();
  app.add_option("--variance-floor", t.variance_floor_scale, "Variance floor as a fraction of the global variance")
      ->capture_default_str();
  app.add_flag("!--no-short-pause", t.graph.short_pause_between_words, "No sp between words");
  app.add_flag("!--no-inter-word-silence", t.graph.silence_between_words, "No SIL between words");
  app.add_flag("!--no-phone-skips", t.topology.phone_skips, "Phones may not skip their middle state");
  app.add_option("--states", t.topology.states_per_phone, "Emitting states per phone HMM")->capture_default_str();
  add_choice_flags(app, "word-hmms", task->word_hmms,
                   "Also train whole-word HMMs for the pronunciations the training alignments use often "
                   "(default: with reference times)");
  app.add_option("--word-hmm-min-count", t.word_hmms.min_count, "Uses a pronunciation needs for a word HMM")
      ->capture_default_str();
  app.add_option("--word-hmm-states", t.word_hmms.states_per_phone, "Word HMM states per phone")->capture_default_str();
  app.add_option("--word-hmm-iterations", t.word_hmms.iterations, "Re-estimation passes after the word HMMs are made")
      ->capture_default_str();
  app.add_option("--word-hmm-mixtures", t.word_hmms.mixtures,
                 "Gaussian components of the word HMM states at the end (0: as --mixtures)")
      ->capture_default_str();
  add_choice_flags(app, "reference-times", task->reference_times,
                   "Confine each word to its transcript's own times in training, so that the model learns where "
                   "the references put word boundaries (default: when every transcript has word times: .align "
                   ".json .TextGrid .lab)");
  app.add_option("--reference-tolerance", t.reference_times.tolerance_frames,
                 "Frames a word may reach beyond its reference times in training (0 fits GRID s1 best)")
      ->capture_default_str();
  app.add_option("--posterior-boundary-scale", task->posterior_boundary_scale,
                 "Put word boundaries at the medians of their forward-backward posteriors, with the acoustic "
                 "log-likelihoods scaled by this (0: the Viterbi path's boundaries); corrections are learnt on top")
      ->capture_default_str();
  app.add_flag(
      "!--no-boundary-corrections", task->learn_boundary_corrections,
      "Do not learn boundary corrections. By default, when the transcripts have word times (.align .json "
      ".TextGrid .lab), the model learns per phone pair how its word boundaries differ from them and "
      "corrects new alignments by as much (Toledano et al. 2003); with --adapt-from and plain-text transcripts, do "
      "not keep the prior's");
  app.add_option("--boundary-min-count", task->boundary_corrections.min_count,
                 "Reference boundaries a phone pair needs for a correction")
      ->capture_default_str();
  app.add_option("--boundary-word-pair-min-count", task->boundary_corrections.word_pair_min_count,
                 "Reference boundaries a pair of words needs for a correction of its own, in place of its phone "
                 "pair's (0: phone pairs only)")
      ->capture_default_str();
  app.add_option("--boundary-max-shift", task->boundary_corrections.max_shift, "Largest correction, seconds")
      ->capture_default_str();
  app.add_option("--boundary-corrections-from", task->boundary_corrections_from,
                 "For transcripts without word times: use the boundary corrections of this model of another voice "
                 "(trained with --no-reference-times --no-word-hmms on transcripts whose times have the wanted "
                 "convention)")
      ->check(CLI::ExistingFile);
  app.add_option(
         "--adapt-from", task->adapt_from,
         "MAP-adapt this model of another voice (e.g. models/grid_s1/aligner_free.hmm) to the corpus instead of "
         "training from a flat start: its HMMs, mixtures and features, and for transcripts without word times "
         "its boundary corrections (Gauvain & Lee 1994)")
      ->check(CLI::ExistingFile);
  app.add_option("--map-prior-weight", t.adaptation.prior_weight,
                 "With --adapt-from: frames of data the prior's parameters count as in each Gaussian (tau)")
      ->capture_default_str();
  app.add_flag("--map-variances", t.adaptation.variances, "With --adapt-from: adapt the variances too");
  app.add_flag("--map-weights", t.adaptation.weights, "With --adapt-from: adapt the mixture weights too");
  app.add_flag("--map-transitions", t.adaptation.transitions,
               "With --adapt-from: re-estimate the transitions too (by maximum likelihood; else the prior's are kept)");
  app.add_option("--adapt-iterations", t.adaptation.iterations, "With --adapt-from: MAP re-estimation passes")
      ->capture_default_str();
  app.add_option("--mllr-iterations", t.adaptation.mllr_iterations,
                 "With --adapt-from: passes of an MLLR transform of all the prior's means before MAP, so that "
                 "Gaussians the corpus barely visits move to the new voice too (Leggetter & Woodland 1995; 0: none)")
      ->capture_default_str();
  app.add_flag("!--no-mllr-silence-class", t.adaptation.mllr_silence_class,
               "With --mllr-iterations: one transform for silence (SIL, sp) and speech alike, not one each");
  app.add_option("--mllr-blocks", t.adaptation.mllr_blocks,
                 "With --mllr-iterations: diagonal blocks of the transform (3: the static, delta and acceleration "
                 "streams; 1: a full matrix)")
      ->capture_default_str();
  app.add_option("--held-out-folds", t.held_out.folds,
                 "Measure the statistics that refuse a bad alignment (score, mismatch) on held-out folds of the "
                 "training utterances, each aligned by a model trained on the other folds (below 2: on the training "
                 "utterances themselves, which fit a model from little data far better than new clips do)")
      ->capture_default_str();
  app.add_option("--held-out-utterances", t.held_out.min_utterances,
                 "Folds are held out until this many utterances are measured (or all are)")
      ->capture_default_str();
  app.add_option("--held-out-max-corpus", t.held_out.max_corpus,
                 "Larger corpora are judged by their training utterances' own figures")
      ->capture_default_str();
  app.add_option("--threads", t.threads, "Threads (0: all cores)")->capture_default_str();
  app.add_option("-o,--output", task->output, "The model file to write")->required();
  return [task]() { align::train_aligner(*task); };
}

const bool registered = register_command("aligner train", setup);

}  // namespace
}  // namespace lipmotion::cli
