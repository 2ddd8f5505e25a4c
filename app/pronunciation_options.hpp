// --lexicon and --strict-lexicon, bound the same way wherever a command pronounces words
// (`align`, `aligner train`, `aligner evaluate`, `animate --audio`): words no lexicon has are
// guessed by eSpeak NG unless --strict-lexicon makes them an error.
#pragma once

#include <cctype>
#include <string>

#include <CLI/CLI.hpp>

#include "align/tasks.hpp"
#include "synth/speech.hpp"

namespace lipmotion::cli {

// `help` as it reads on a command where the option applies only in `context` ("With --audio"):
// "With --audio: help…"; unchanged without a context.
inline std::string help_in_context(const std::string& context, std::string help) {
  if (context.empty()) return help;
  if (!help.empty()) help.front() = static_cast<char>(std::tolower(static_cast<unsigned char>(help.front())));
  return context + ": " + help;
}

// Adds the options to `app`, writing into `pronunciation` (which must outlive the parse).
inline void add_pronunciation_options(CLI::App& app, align::PronunciationOptions& pronunciation,
                                      const std::string& context = "") {
  pronunciation.guess = [](std::string_view word) { return synth::guess_pronunciation(word); };
  app.add_option("--lexicon", pronunciation.lexicons,
                 help_in_context(context, "Extra pronunciations in CMUdict form (repeatable)"));
  app.add_flag_callback(
      "--strict-lexicon", [&pronunciation] { pronunciation.guess = nullptr; },
      help_in_context(context, "Words in no lexicon are an error (default: eSpeak NG guesses them, with a warning)"));
}

}  // namespace lipmotion::cli
