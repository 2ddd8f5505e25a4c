// --lexicon and --strict-lexicon, bound the same way wherever a command pronounces words
// (`align`, `aligner train`, `aligner evaluate`): words no lexicon has are guessed by eSpeak NG
// unless --strict-lexicon makes them an error.
#pragma once

#include <CLI/CLI.hpp>

#include "align/tasks.hpp"
#include "synth/speech.hpp"

namespace lipmotion::cli {

// Adds the options to `app`, writing into `pronunciation` (which must outlive the parse).
inline void add_pronunciation_options(CLI::App& app, align::PronunciationOptions& pronunciation) {
  pronunciation.guess = [](std::string_view word) { return synth::guess_pronunciation(word); };
  app.add_option("--lexicon", pronunciation.lexicons, "Extra pronunciations in CMUdict form (repeatable)");
  app.add_flag_callback("--strict-lexicon", [&pronunciation] { pronunciation.guess = nullptr; },
                        "Words in no lexicon are an error (default: eSpeak NG guesses them, with a warning)");
}

}  // namespace lipmotion::cli
