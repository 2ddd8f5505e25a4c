// lipmotion phones "TEXT" [--lexicon FILE]: each word's pronunciations, one line per variant (eSpeak NG's
// guess for a word in no lexicon, unless --strict-lexicon).
#include <cstdio>

#include "command.hpp"
#include "phonetics/tasks.hpp"
#include "synth/speech.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<phonetics::PhonesOptions>();
  app.add_option("text", options->text, "Words to pronounce (numbers are spelled out)")->required();
  app.add_option("--lexicon", options->lexicons,
                 "Extra pronunciations, CMUdict format ('word PH ON ES', variants 'word(2)'); a word "
                 "defined here replaces the dictionary's pronunciations. Repeatable")
      ->allow_extra_args(false);
  app.add_option("--dictionary", options->dictionary, "The main dictionary (default: pocketsphinx-en-us's CMUdict)");
  options->guess = [](std::string_view word) { return synth::guess_pronunciation(word); };
  app.add_flag_callback(
      "--strict-lexicon", [options] { options->guess = nullptr; },
      "Words in no lexicon are an error (default: eSpeak NG guesses them, with a warning)");
  return [options]() {
    const std::string listing = phonetics::list_pronunciations(*options);
    std::fwrite(listing.data(), 1, listing.size(), stdout);
  };
}

const bool registered = register_command("phones", setup);

}  // namespace
}  // namespace lipmotion::cli
