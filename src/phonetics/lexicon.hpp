// Pronunciations (docs/PHONES.md, "The phone set"): CMUdict as shipped by Debian's pocketsphinx-en-us, with all its
// variants, plus the user's extra words (--lexicon); text normalisation into dictionary words.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "phonetics/phone_set.hpp"

namespace lipmotion::phonetics {

using Pronunciation = std::vector<PhoneId>;

std::filesystem::path default_cmudict_path();  // /usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict

// Pronunciations CMUdict (North American English) lacks for words that speakers elsewhere say
// otherwise, kept as further variants so that an aligner takes whichever the speaker says: the
// letter Z as "zed" (GRID's British speakers spell with it).
inline constexpr std::string_view kCommonwealthVariants = "z(2) Z EH D\n";

class Lexicon {
 public:
  // Reads a dictionary in CMUdict form: `word PH ON ES` a line, variants as `word(2) …`, phones
  // with or without stress digits, `;;;` and `#` lines ignored, then adds kCommonwealthVariants
  // it lacks. Error naming file and line for anything else (unknown phone, word without phones,
  // non-UTF-8 bytes).
  static Lexicon load(const std::filesystem::path& dict = default_cmudict_path());

  // Adds the words of another file of the same form (--lexicon). A word the file defines
  // REPLACES every pronunciation it had before (so a file can correct the dictionary); the
  // file's own variants of that word (`word`, `word(2)` …) are all kept, in file order.
  void add_file(const std::filesystem::path& file);

  // All pronunciations of a word (case-insensitive), variants in dictionary order; nullptr when
  // the word is unknown.
  const std::vector<Pronunciation>* find(std::string_view word) const;

  // Adds a pronunciation of a word after its others (a new variant; the word's first if new).
  void add(std::string_view word, Pronunciation pronunciation);

  std::size_t size() const { return words_.size(); }  // distinct words

 private:
  // `replace`: a word's first entry in this text discards its earlier pronunciations. `file`
  // names the text in errors.
  void parse(std::string_view text, const std::filesystem::path& file, bool replace);
  // Adds the entries' pronunciations (CMUdict form) that their words do not have yet.
  void add_missing_variants(std::string_view entries);
  std::unordered_map<std::string, std::vector<Pronunciation>> words_;
};

// Splits text into lexicon words: lower-case; blanks and hyphens separate words; punctuation is
// dropped except apostrophes inside a word ("don't", "o'clock"; typographic ’ counts as ');
// numbers are spelled out: "2" -> "two", "42" -> "forty two", "1,500" -> "one thousand five
// hundred", "3.5" -> "three point five", "007" -> "zero zero seven".
std::vector<std::string> normalize_words(std::string_view text);

// The pronunciations of each word, in order. Throws Error("unknown words: foo, bar (add them
// with --lexicon FILE)") naming every out-of-vocabulary word once, in order of appearance.
std::vector<std::vector<Pronunciation>> pronounce(const Lexicon& lexicon, const std::vector<std::string>& words);

// The words of `words` that the lexicon lacks, each once, in order of appearance.
std::vector<std::string> unknown_words(const Lexicon& lexicon, const std::vector<std::string>& words);

// A pronunciation for a word no lexicon has (eSpeak NG's letter-to-sound rules, bound by the
// CLI: only the synth stage links eSpeak). Throws Error when it has none.
using PronunciationGuesser = std::function<Pronunciation(std::string_view word)>;

// Adds `guess`'s pronunciation of every word of `words` the lexicon lacks, with a warning naming
// the word and the phones (a guess can be wrong; a --lexicon entry fixes it).
void add_guesses(Lexicon& lexicon, const std::vector<std::string>& words, const PronunciationGuesser& guess);

// Phone names joined by spaces: "T UW".
std::string format_pronunciation(const Pronunciation& pronunciation);

}  // namespace lipmotion::phonetics
