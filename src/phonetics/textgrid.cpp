// Praat TextGrid files. Both of Praat's text forms hold the same sequence of values (numbers,
// "strings" and <flags>); the long form only adds names ("xmin =", "item [1]:") between them.
// So the reader tokenises values, skipping names and bracketed indices, and reads the sequence.
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"

namespace lipmotion::phonetics::label_formats {
namespace fs = std::filesystem;
namespace {

struct Token {
  enum Kind { number, string, flag } kind;
  std::string text;  // the string's content or flag's name
  double value = 0.0;
  std::size_t line = 0;
};

const char* kind_name(Token::Kind kind) {
  switch (kind) {
    case Token::number:
      return "a number";
    case Token::string:
      return "a quoted string";
    case Token::flag:
      return "a <flag>";
  }
  return "a value";
}

std::vector<Token> tokenize(std::string_view text, const fs::path& file) {
  std::vector<Token> tokens;
  std::size_t line = 1;
  std::size_t i = 0;
  const auto fail = [&](const std::string& message) { throw Error(fmt::format("line {}: {}", line, message), file); };
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '!') {  // a comment, to the end of the line
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (c == '"') {
      Token token{Token::string, {}, 0.0, line};
      for (++i;; ++i) {
        if (i >= text.size()) fail("unterminated string (truncated file?)");
        if (text[i] == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') {
            token.text += '"';
            ++i;
          } else {
            ++i;
            break;
          }
        } else {
          if (text[i] == '\n') ++line;
          token.text += text[i];
        }
      }
      tokens.push_back(std::move(token));
    } else if (c == '<') {
      const std::size_t close = text.find('>', i);
      if (close == std::string_view::npos || text.substr(i, close - i).find('\n') != std::string_view::npos)
        fail("unterminated <flag>");
      tokens.push_back({Token::flag, std::string(text.substr(i + 1, close - i - 1)), 0.0, line});
      i = close + 1;
    } else if (c == '[') {  // an index in the long form: "item [1]:"
      const std::size_t close = text.find(']', i);
      if (close == std::string_view::npos) fail("unterminated '['");
      i = close + 1;
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
      std::size_t j = i;
      while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j])) && text[j] != '!') ++j;
      const auto value = parse_number(text.substr(i, j - i));
      if (!value) fail("'" + shorten(text.substr(i, j - i)) + "' is not a number");
      tokens.push_back({Token::number, {}, *value, line});
      i = j;
    } else if (c == '=' || c == ':' || c == '?') {  // punctuation of the long form's names
      ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {  // a name: "xmin", "intervals"
      while (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_')) ++i;
    } else {
      // A control or non-ASCII byte is named by its value: the message stays one printable line.
      const auto byte = static_cast<unsigned char>(c);
      fail(std::isprint(byte) ? fmt::format("unexpected character '{}'", c)
                              : fmt::format("unexpected byte 0x{:02x}", byte));
    }
  }
  return tokens;
}

class TokenReader {
 public:
  TokenReader(std::vector<Token> tokens, const fs::path& file) : tokens_(std::move(tokens)), file_(file) {}

  const Token& next(Token::Kind kind, std::string_view what) {
    if (pos_ >= tokens_.size())
      throw Error(fmt::format("truncated TextGrid: ended where {} ({}) was expected", kind_name(kind), what), file_);
    const Token& token = tokens_[pos_++];
    if (token.kind != kind)
      throw Error(
          fmt::format("line {}: expected {} ({}), found {}", token.line, kind_name(kind), what, kind_name(token.kind)),
          file_);
    return token;
  }
  double number(std::string_view what) { return next(Token::number, what).value; }
  std::size_t count(std::string_view what) {
    const Token& token = next(Token::number, what);
    // Bounded before the cast (a double beyond size_t's range has no size_t value): every item
    // counted takes at least one value of the file.
    if (!(token.value >= 0 && token.value <= static_cast<double>(tokens_.size())) ||
        token.value != std::floor(token.value))
      throw Error(
          fmt::format("line {}: {} must be a whole number, at most the file's number of values", token.line, what),
          file_);
    return static_cast<std::size_t>(token.value);
  }
  bool at_end() const { return pos_ >= tokens_.size(); }
  std::size_t line() const {
    return pos_ < tokens_.size() ? tokens_[pos_].line : tokens_.empty() ? 0 : tokens_.back().line;
  }

 private:
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  const fs::path& file_;
};

struct TierInterval {
  double start = 0.0, end = 0.0;
  std::string text;
  std::size_t line = 0;  // where it was read
};

struct Tier {
  std::string name;
  bool intervals = true;  // IntervalTier (else TextTier, points: not used here)
  std::vector<TierInterval> items;
};

// Shortest text that reads back as the same double, so that times survive the round trip.
std::string format_seconds(double seconds) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, seconds);
  return std::string(buffer, result.ptr);
}

bool tier_named(const Tier& tier, std::string_view name) {
  const std::string lower = to_lower(trim(tier.name));
  return lower == name || lower.ends_with(" - " + std::string(name));  // MFA: "speaker - words"
}

void write_tier(std::ostream& out, std::size_t index, std::string_view name, double duration,
                const std::vector<TierInterval>& labelled, std::string_view gap_text) {
  // Praat's interval tiers cover [xmin, xmax] without gaps: gaps become intervals of gap_text.
  std::vector<TierInterval> intervals;
  double at = 0.0;
  for (const TierInterval& item : labelled) {
    if (item.start > at) intervals.push_back({at, item.start, std::string(gap_text)});
    intervals.push_back(item);
    at = item.end;
  }
  if (at < duration || intervals.empty()) intervals.push_back({at, std::max(duration, at), std::string(gap_text)});
  out << "    item [" << index << "]:\n"
      << "        class = \"IntervalTier\" \n"
      << "        name = \"" << name << "\" \n"
      << "        xmin = 0 \n"
      << "        xmax = " << format_seconds(duration) << " \n"
      << "        intervals: size = " << intervals.size() << " \n";
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    std::string text;
    for (const char c : intervals[i].text) text += c == '"' ? std::string("\"\"") : std::string(1, c);
    out << "        intervals [" << i + 1 << "]:\n"
        << "            xmin = " << format_seconds(intervals[i].start) << " \n"
        << "            xmax = " << format_seconds(intervals[i].end) << " \n"
        << "            text = \"" << text << "\" \n";
  }
}

}  // namespace

Alignment read_textgrid(std::string_view text, const fs::path& file) {
  TokenReader in(tokenize(text, file), file);
  const Token& type = in.next(Token::string, "File type = \"ooTextFile\"");
  if (!type.text.starts_with("ooTextFile"))
    throw Error("not a Praat text file (File type is not \"ooTextFile\")", file);
  if (in.next(Token::string, "Object class = \"TextGrid\"").text != "TextGrid")
    throw Error("not a TextGrid (Object class is not \"TextGrid\")", file);
  const double xmin = in.number("xmin");
  const double xmax = in.number("xmax");
  if (!(xmin >= 0.0) || !(xmax > xmin))
    throw Error(
        fmt::format("the TextGrid's times xmin = {}, xmax = {} are not a time span from 0 or later", xmin, xmax), file);
  const Token& exists = in.next(Token::flag, "tiers? <exists>");
  std::vector<Tier> tiers;
  if (exists.text == "exists") {
    const std::size_t size = in.count("the number of tiers");
    for (std::size_t t = 0; t < size; ++t) {
      Tier tier;
      const std::string kind = in.next(Token::string, "the tier's class").text;
      if (kind != "IntervalTier" && kind != "TextTier")
        throw Error(fmt::format("line {}: unknown tier class \"{}\"", in.line(), shorten(kind)), file);
      tier.intervals = kind == "IntervalTier";
      tier.name = in.next(Token::string, "the tier's name").text;
      in.number("the tier's xmin");
      in.number("the tier's xmax");
      const std::size_t items = in.count("the tier's number of intervals");
      for (std::size_t i = 0; i < items; ++i) {
        TierInterval item{};
        item.line = in.line();
        item.start = in.number("an interval's xmin");
        item.end = tier.intervals ? in.number("an interval's xmax") : item.start;
        item.text = in.next(Token::string, "an interval's text").text;
        tier.items.push_back(std::move(item));
      }
      tiers.push_back(std::move(tier));
    }
  }
  if (!in.at_end()) throw Error(fmt::format("line {}: unexpected content after the last tier", in.line()), file);

  const auto find_tier = [&](std::string_view name) -> const Tier* {
    for (const Tier& tier : tiers)
      if (tier.intervals && tier_named(tier, name)) return &tier;
    return nullptr;
  };
  const Tier* phones = find_tier("phones");
  if (phones == nullptr) throw Error("no interval tier named \"phones\"", file);

  Alignment alignment;
  alignment.duration = xmax;
  IntervalChecker phone_checker(file);
  for (const TierInterval& item : phones->items) {
    const std::string where = fmt::format("line {}", item.line);
    phone_checker.check(item.start, item.end, where);
    const std::string_view label = trim(item.text);
    if (label == "-") continue;  // a gap: no phone known here
    const auto phone = label.empty() ? std::optional<PhoneId>(kSilence) : find_phone(label);
    if (!phone || *phone == kNoPhone)
      throw Error(fmt::format("{}: unknown phone label '{}'", where, shorten(label)), file);
    alignment.phones.push_back({*phone, item.start, item.end});
  }
  if (const Tier* words = find_tier("words")) {
    IntervalChecker word_checker(file);
    std::size_t first_phone = 0;  // both tiers are in time order: one pass over the phones
    for (const TierInterval& item : words->items) {
      word_checker.check(item.start, item.end, fmt::format("line {}", item.line));
      if (is_silence_word(item.text)) continue;
      WordInterval word{std::string(trim(item.text)), item.start, item.end, {}};
      while (first_phone < alignment.phones.size() && alignment.phones[first_phone].end <= word.start) ++first_phone;
      for (std::size_t p = first_phone; p < alignment.phones.size() && alignment.phones[p].start < word.end; ++p)
        if (phone_within(alignment.phones[p], word)) word.phones.push_back(alignment.phones[p]);
      alignment.words.push_back(std::move(word));
    }
  }
  finish(alignment, file);
  return alignment;
}

void write_textgrid(std::ostream& out, const Alignment& alignment) {
  double duration = alignment.duration;
  if (!alignment.phones.empty()) duration = std::max(duration, alignment.phones.back().end);
  if (!alignment.words.empty()) duration = std::max(duration, alignment.words.back().end);
  std::vector<TierInterval> words, phones;
  for (const WordInterval& w : alignment.words) words.push_back({w.start, w.end, w.word});
  for (const PhoneInterval& p : alignment.phones) phones.push_back({p.start, p.end, std::string(phone_name(p.phone))});
  out << "File type = \"ooTextFile\"\n"
      << "Object class = \"TextGrid\"\n\n"
      << "xmin = 0 \n"
      << "xmax = " << format_seconds(duration) << " \n"
      << "tiers? <exists> \n"
      << "size = 2 \n"
      << "item []: \n";
  write_tier(out, 1, "words", duration, words, "");
  write_tier(out, 2, "phones", duration, phones, "-");
}

}  // namespace lipmotion::phonetics::label_formats
