// The work behind `lipmotion phones`: its options (with their checks) and the call that does it,
// so that the CLI only binds options.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "phonetics/lexicon.hpp"

namespace lipmotion::phonetics {

struct PhonesOptions {
  std::string text;
  std::filesystem::path dictionary;             // default_cmudict_path() when empty
  std::vector<std::filesystem::path> lexicons;  // --lexicon: extra words, in order
  PronunciationGuesser guess;                   // for words in no lexicon; none: they are an error
  void validate() const;                        // UsageError when the text has no words
};

// One line per word and pronunciation variant, "word<TAB>PH ON ES", words in text order. Error
// listing every unknown word when there is no guesser.
std::string list_pronunciations(const PhonesOptions& options);

}  // namespace lipmotion::phonetics
