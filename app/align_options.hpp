// The aligner's options (align::AlignOptions: how an alignment is checked and where its word
// boundaries go), bound the same way wherever a command aligns words to speech (`align`,
// `aligner evaluate`, `animate --audio`).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "align/aligner.hpp"
#include "pronunciation_options.hpp"

namespace lipmotion::cli {

// Adds the options to `app`, writing into `options` (which must outlive the parse). `context`
// (e.g. "With --audio and words") opens each help line on a command where they apply only
// sometimes.
inline void add_align_options(CLI::App& app, align::AlignOptions& options, const std::string& context = "") {
  app.add_option("--max-score-deviations", options.max_score_deviations,
                 help_in_context(context,
                                 "Refuse alignments scoring this many standard deviations below the "
                                 "training utterances"))
      ->capture_default_str();
  app.add_option("--mismatch-threshold", options.min_mismatch_threshold,
                 help_in_context(context,
                                 "Refuse alignments scoring more than this per frame below free phone "
                                 "recognition (raised to the model's training mean + 6 deviations when "
                                 "that is higher)"))
      ->capture_default_str();
  app.add_option("--local-mismatch-deviations", options.max_local_mismatch_deviations,
                 help_in_context(context,
                                 "Refuse alignments whose worst stretch falls below free phone recognition "
                                 "by more than the model's held-out mean + this many deviations (or, when "
                                 "that is higher, than its held-out wrong transcripts' mean less "
                                 "--wrong-local-mismatch-deviations)"))
      ->capture_default_str();
  app.add_option("--wrong-local-mismatch-deviations", options.wrong_local_mismatch_deviations,
                 help_in_context(context,
                                 "How many deviations below the held-out wrong transcripts' mean local "
                                 "mismatch the local check may refuse from"))
      ->capture_default_str();
  app.add_flag("!--no-short-pause", options.graph.short_pause_between_words,
               help_in_context(context, "No sp between words"));
  app.add_flag("!--no-inter-word-silence", options.graph.silence_between_words,
               help_in_context(context, "No SIL between words"));
  app.add_flag("!--no-posterior-boundaries", options.posterior_boundaries,
               help_in_context(context,
                               "Word boundaries from the Viterbi path even when the model puts them at "
                               "their posterior medians"));
  app.add_flag("!--no-boundary-corrections", options.correct_boundaries,
               help_in_context(context,
                               "Leave the word boundaries where the HMMs put them (no corrections learnt "
                               "in training)"));
}

}  // namespace lipmotion::cli
