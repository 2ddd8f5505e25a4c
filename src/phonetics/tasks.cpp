#include "phonetics/tasks.hpp"

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion::phonetics {

void PhonesOptions::validate() const {
  if (normalize_words(text).empty()) throw UsageError("no words in the text '" + shorten(text) + "'");
}

std::string list_pronunciations(const PhonesOptions& options) {
  options.validate();
  Lexicon lexicon = Lexicon::load(options.dictionary.empty() ? default_cmudict_path() : options.dictionary);
  for (const auto& file : options.lexicons) lexicon.add_file(file);
  const std::vector<std::string> words = normalize_words(options.text);
  if (options.guess) add_guesses(lexicon, words, options.guess);
  const auto pronunciations = pronounce(lexicon, words);
  std::string listing;
  for (std::size_t i = 0; i < words.size(); ++i)
    for (const Pronunciation& variant : pronunciations[i])
      listing += words[i] + "\t" + format_pronunciation(variant) + "\n";
  return listing;
}

}  // namespace lipmotion::phonetics
