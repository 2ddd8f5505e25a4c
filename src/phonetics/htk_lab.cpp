// HTK label files (HTK Book, "Label files"): `start end LABEL [score]`, times in 100 ns units.
// As HVite writes word-level alignments, a phone line may carry the word it starts as an
// auxiliary label: `start end PHONE [score] WORD [score]`; the word lasts to its last phone
// before the next word or a silence.
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::phonetics::label_formats {
namespace fs = std::filesystem;
namespace {
constexpr double kHtkUnitsPerSecond = 1e7;
}

Alignment read_htk_lab(std::string_view text, const fs::path& file) {
  Alignment alignment;
  IntervalChecker checker(file);
  LineCursor lines(text);
  std::string_view line;
  std::optional<WordInterval> word;  // the word being read, from an auxiliary label
  const auto close_word = [&]() {
    if (word && !word->phones.empty()) {
      word->end = word->phones.back().end;
      alignment.words.push_back(std::move(*word));
    }
    word.reset();
  };
  while (lines.next(line)) {
    const auto fields = split_whitespace(line);
    if (fields.empty()) continue;
    if (fields[0] == "///")
      throw Error(lines.at("multiple alternative transcriptions ('///') are not supported"), file);
    if (fields.size() < 3) {
      if (!parse_integer(fields[0]))
        throw Error(lines.at("a label without times: an alignment needs 'start end PHONE' (times in 100 ns)"), file);
      throw Error(lines.at("expected 'start end PHONE [score] [WORD [score]]' (times in 100 ns units)"), file);
    }
    const auto start = parse_integer(fields[0]);
    const auto end = parse_integer(fields[1]);
    if (!start || !end)
      throw Error(lines.at("times must be integers in 100 ns units, got '" + shorten(fields[0]) + " " +
                           shorten(fields[1]) + "'"),
                  file);
    // After the label: an optional score, then an optional auxiliary (word) label and its score.
    std::size_t next = 3;
    if (next < fields.size() && parse_number(fields[next])) ++next;
    std::optional<std::string_view> word_label;
    if (next < fields.size()) word_label = fields[next++];
    if (next < fields.size() && parse_number(fields[next])) ++next;
    if (next < fields.size())
      throw Error(lines.at("expected 'start end PHONE [score] [WORD [score]]', found more fields"), file);

    const auto phone = find_phone(fields[2]);
    if (!phone || *phone == kNoPhone) throw Error(lines.at("unknown phone label '" + shorten(fields[2]) + "'"), file);
    const PhoneInterval interval{*phone, static_cast<double>(*start) / kHtkUnitsPerSecond,
                                 static_cast<double>(*end) / kHtkUnitsPerSecond};
    checker.check(interval.start, interval.end, lines.where());
    alignment.phones.push_back(interval);

    if (word_label || interval.phone == kSilence) close_word();
    if (word_label && !is_silence_word(*word_label))
      word = WordInterval{std::string(*word_label), interval.start, interval.end, {}};
    if (word && interval.phone != kSilence) word->phones.push_back(interval);
  }
  close_word();
  finish(alignment, file);
  return alignment;
}

void write_htk_lab(std::ostream& out, const Alignment& alignment) {
  for (const PhoneInterval& p : alignment.phones) {
    out << std::llround(p.start * kHtkUnitsPerSecond) << ' ' << std::llround(p.end * kHtkUnitsPerSecond) << ' '
        << phone_name(p.phone) << '\n';
  }
}

}  // namespace lipmotion::phonetics::label_formats
