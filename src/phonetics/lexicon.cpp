#include "phonetics/lexicon.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
#include <unordered_set>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::phonetics {
namespace fs = std::filesystem;
namespace {

bool all_digits(std::string_view s) {
  if (s.empty()) return false;
  for (const char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

// "word(2)" -> "word"; a word without a variant suffix is returned whole.
std::string_view strip_variant(std::string_view entry) {
  if (!entry.ends_with(')')) return entry;
  const std::size_t open = entry.rfind('(');
  if (open == std::string_view::npos || open == 0) return entry;
  if (!all_digits(entry.substr(open + 1, entry.size() - open - 2))) return entry;
  return entry.substr(0, open);
}

// CMUdict's phones are one or two capital letters: a table lookup instead of find_phone's
// general matching, which made a third of the loading time. Anything else (stress digits, lower
// case in a user's file) goes through find_phone.
std::optional<PhoneId> dictionary_phone(std::string_view label) {
  static const auto table = [] {
    std::array<PhoneId, 27 * 27> t;
    t.fill(kNoPhone);
    for (std::size_t i = 0; i < kPhoneCount; ++i) {
      const std::string_view name = kPhoneNames[i];
      t[static_cast<std::size_t>(name[0] - 'A') * 27 +
        (name.size() > 1 ? static_cast<std::size_t>(name[1] - 'A' + 1) : 0)] = static_cast<PhoneId>(i);
    }
    return t;
  }();
  const auto capital = [](char c) { return c >= 'A' && c <= 'Z'; };
  if (label.size() == 1 && capital(label[0])) {
    if (const PhoneId id = table[static_cast<std::size_t>(label[0] - 'A') * 27]; id != kNoPhone) return id;
  } else if (label.size() == 2 && capital(label[0]) && capital(label[1])) {
    const PhoneId id =
        table[static_cast<std::size_t>(label[0] - 'A') * 27 + static_cast<std::size_t>(label[1] - 'A' + 1)];
    if (id != kNoPhone) return id;
  }
  const auto phone = find_phone(label);
  if (phone == kNoPhone) return std::nullopt;  // "-" is no phone of a pronunciation
  return phone;
}

// --- numbers as words -------------------------------------------------------------------------

constexpr std::array<std::string_view, 20> kSmall = {
    "zero", "one",    "two",    "three",    "four",     "five",    "six",     "seven",     "eight",    "nine",
    "ten",  "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen"};
constexpr std::array<std::string_view, 10> kTens = {"",      "",      "twenty",  "thirty", "forty",
                                                    "fifty", "sixty", "seventy", "eighty", "ninety"};
constexpr std::array<std::string_view, 5> kScales = {"", "thousand", "million", "billion", "trillion"};

void spell_below_thousand(unsigned n, std::vector<std::string>& out) {
  if (n >= 100) {
    out.emplace_back(kSmall[n / 100]);
    out.emplace_back("hundred");
    n %= 100;
  }
  if (n >= 20) {
    out.emplace_back(kTens[n / 10]);
    if (n % 10 != 0) out.emplace_back(kSmall[n % 10]);
  } else if (n > 0) {
    out.emplace_back(kSmall[n]);
  }
}

void spell_digits_one_by_one(std::string_view digits, std::vector<std::string>& out) {
  for (const char c : digits) out.emplace_back(kSmall[static_cast<unsigned>(c - '0')]);
}

// A run of decimal digits as English words. Leading zeros ("007") and numbers too long for the
// scale words are read digit by digit, as people read codes.
void spell_integer(std::string_view digits, std::vector<std::string>& out) {
  if ((digits.size() > 1 && digits.front() == '0') || digits.size() > 3 * kScales.size()) {
    spell_digits_one_by_one(digits, out);
    return;
  }
  if (digits == "0") {
    out.emplace_back("zero");
    return;
  }
  // Groups of three digits from the left, each followed by its scale word.
  const std::size_t groups = (digits.size() + 2) / 3;
  std::size_t pos = 0;
  for (std::size_t g = groups; g-- > 0;) {
    const std::size_t length = digits.size() - pos - 3 * g;
    unsigned value = 0;
    for (std::size_t i = 0; i < length; ++i) value = value * 10 + static_cast<unsigned>(digits[pos + i] - '0');
    pos += length;
    if (value == 0) continue;
    spell_below_thousand(value, out);
    if (g > 0) out.emplace_back(kScales[g]);
  }
}

// One blank/hyphen-separated token: punctuation dropped (apostrophes kept inside the word),
// numbers spelled out.
void normalize_token(std::string_view token, std::vector<std::string>& out) {
  // "1,500" and "3.5": separators between digits belong to the number.
  std::string number;
  std::size_t point = std::string::npos;
  bool numeric = !token.empty();
  for (std::size_t i = 0; i < token.size() && numeric; ++i) {
    const char c = token[i];
    const bool inner = i > 0 && i + 1 < token.size() && std::isdigit(static_cast<unsigned char>(token[i - 1])) &&
                       std::isdigit(static_cast<unsigned char>(token[i + 1]));
    if (std::isdigit(static_cast<unsigned char>(c)))
      number += c;
    else if (c == ',' && inner && point == std::string::npos)
      continue;
    else if (c == '.' && inner && point == std::string::npos)
      point = number.size();
    else if (std::ispunct(static_cast<unsigned char>(c)) && (i == 0 || i + 1 == token.size()))
      continue;
    else
      numeric = false;
  }
  if (numeric && !number.empty()) {
    const std::string_view digits(number);
    spell_integer(digits.substr(0, point), out);
    if (point != std::string::npos) {
      out.emplace_back("point");
      spell_digits_one_by_one(digits.substr(point), out);
    }
    return;
  }

  std::string word;
  for (const char c : token) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x80 || std::isalnum(u) || c == '\'') word += static_cast<char>(std::tolower(u));
  }
  // Apostrophes only inside a word: quotes around it are punctuation.
  const std::size_t first = word.find_first_not_of('\'');
  if (first == std::string::npos) return;
  word = word.substr(first, word.find_last_not_of('\'') - first + 1);
  if (all_digits(word)) {
    spell_integer(word, out);
    return;
  }
  out.push_back(std::move(word));
}

}  // namespace

fs::path default_cmudict_path() { return "/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"; }

Lexicon Lexicon::load(const fs::path& dict) {
  std::error_code ec;
  if (dict == default_cmudict_path() && !fs::exists(dict, ec))
    throw Error("no such file (CMUdict comes with Debian's pocketsphinx-en-us: run scripts/setup)", dict);
  Lexicon lexicon;
  lexicon.words_.reserve(140000);
  lexicon.parse(read_text(dict), dict, false);
  lexicon.add_missing_variants(kCommonwealthVariants);
  return lexicon;
}

void Lexicon::add_file(const fs::path& file) { parse(read_text(file), file, true); }

void Lexicon::add_missing_variants(std::string_view entries) {
  Lexicon extra;
  extra.parse(entries, "the built-in pronunciations", false);
  for (auto& [word, pronunciations] : extra.words_) {
    std::vector<Pronunciation>& variants = words_[word];
    for (Pronunciation& pronunciation : pronunciations)
      if (std::find(variants.begin(), variants.end(), pronunciation) == variants.end())
        variants.push_back(std::move(pronunciation));
  }
}

void Lexicon::add(std::string_view word, Pronunciation pronunciation) {
  words_[to_lower(word)].push_back(std::move(pronunciation));
}

void Lexicon::parse(std::string_view text, const fs::path& file, bool replace) {
  std::unordered_set<std::string> replaced;
  LineCursor lines(text);
  std::string_view line;
  std::size_t entries = 0;
  while (lines.next(line)) {
    line = trim(line);
    if (line.empty() || line.starts_with(";;;") || line.starts_with('#')) continue;
    const std::size_t blank = line.find_first_of(" \t");
    if (blank == std::string_view::npos) throw Error(lines.at("a word without phones: '" + shorten(line) + "'"), file);
    const std::string word = to_lower(strip_variant(line.substr(0, blank)));
    Pronunciation pronunciation;
    for (const std::string_view label : split_whitespace(line.substr(blank))) {
      const auto phone = dictionary_phone(label);
      if (!phone)
        throw Error(lines.at("unknown phone '" + shorten(label) + "' in the entry for '" + shorten(word) + "'"), file);
      pronunciation.push_back(*phone);
    }
    std::vector<Pronunciation>& variants = words_[word];
    if (replace && replaced.insert(word).second) variants.clear();
    variants.push_back(std::move(pronunciation));
    ++entries;
  }
  if (entries == 0) throw Error("no dictionary entries (expected lines 'word PH ON ES')", file);
}

const std::vector<Pronunciation>* Lexicon::find(std::string_view word) const {
  const auto it = words_.find(to_lower(word));
  return it == words_.end() ? nullptr : &it->second;
}

std::vector<std::string> normalize_words(std::string_view text) {
  // Typographic apostrophes (U+2019, U+2018) become ASCII ones before splitting.
  std::string plain;
  plain.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.substr(i, 3) == "\xE2\x80\x99" || text.substr(i, 3) == "\xE2\x80\x98") {
      plain += '\'';
      i += 2;
    } else {
      plain += text[i];
    }
  }
  std::vector<std::string> words;
  std::size_t i = 0;
  const auto separator = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || c == '-'; };
  while (i < plain.size()) {
    while (i < plain.size() && separator(plain[i])) ++i;
    std::size_t j = i;
    while (j < plain.size() && !separator(plain[j])) ++j;
    if (j > i) normalize_token(std::string_view(plain).substr(i, j - i), words);
    i = j;
  }
  return words;
}

std::vector<std::string> unknown_words(const Lexicon& lexicon, const std::vector<std::string>& words) {
  std::vector<std::string> unknown;
  for (const std::string& word : words)
    if (lexicon.find(word) == nullptr && std::find(unknown.begin(), unknown.end(), word) == unknown.end())
      unknown.push_back(word);
  return unknown;
}

void add_guesses(Lexicon& lexicon, const std::vector<std::string>& words, const PronunciationGuesser& guess) {
  for (const std::string& word : unknown_words(lexicon, words)) {
    Pronunciation phones = guess(word);
    warn("'{}' is in no lexicon: guessed as {} (a --lexicon FILE entry overrides it)", word,
         format_pronunciation(phones));
    lexicon.add(word, std::move(phones));
  }
}

std::vector<std::vector<Pronunciation>> pronounce(const Lexicon& lexicon, const std::vector<std::string>& words) {
  std::vector<std::vector<Pronunciation>> result;
  result.reserve(words.size());
  for (const std::string& word : words)
    if (const auto* variants = lexicon.find(word)) result.push_back(*variants);
  if (const std::vector<std::string> unknown = unknown_words(lexicon, words); !unknown.empty()) {
    std::string list;
    for (const std::string& word : unknown) list += (list.empty() ? "" : ", ") + word;
    throw Error("unknown words: " + list + " (add them with --lexicon FILE)");
  }
  return result;
}

std::string format_pronunciation(const Pronunciation& pronunciation) {
  std::string text;
  for (const PhoneId phone : pronunciation) {
    if (!text.empty()) text += ' ';
    text += phone_name(phone);
  }
  return text;
}

}  // namespace lipmotion::phonetics
