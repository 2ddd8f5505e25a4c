// HTK label files (HTK Book, "Label files"): `start end LABEL [score]`, times in 100 ns units.
#include <cmath>

#include "core/error.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::label_formats {
namespace fs = std::filesystem;
namespace {
constexpr double kHtkUnitsPerSecond = 1e7;
}

Alignment read_htk_lab(std::string_view text, const fs::path& file) {
  Alignment alignment;
  IntervalChecker checker(file);
  LineCursor lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const auto fields = split_whitespace(line);
    if (fields.empty()) continue;
    if (fields[0] == "///") throw Error(lines.at("multiple alternative transcriptions ('///') are not supported"), file);
    if (fields.size() < 3 || fields.size() > 4) {
      if (fields.size() <= 2 && !parse_integer(fields[0]))
        throw Error(lines.at("a label without times: an alignment needs 'start end PHONE' (times in 100 ns)"), file);
      throw Error(lines.at("expected 'start end PHONE [score]' (times in 100 ns units)"), file);
    }
    const auto start = parse_integer(fields[0]);
    const auto end = parse_integer(fields[1]);
    if (!start || !end)
      throw Error(lines.at("times must be integers in 100 ns units, got '" + std::string(fields[0]) + " " +
                           std::string(fields[1]) + "'"),
                  file);
    if (fields.size() == 4 && !parse_number(fields[3]))
      throw Error(lines.at("the score '" + std::string(fields[3]) + "' is not a number"), file);
    const auto phone = find_phone(fields[2]);
    if (!phone || *phone == kNoPhone) throw Error(lines.at("unknown phone label '" + std::string(fields[2]) + "'"), file);
    PhoneInterval interval{*phone, static_cast<double>(*start) / kHtkUnitsPerSecond,
                           static_cast<double>(*end) / kHtkUnitsPerSecond};
    checker.check(interval.start, interval.end, lines.where());
    alignment.phones.push_back(interval);
  }
  finish(alignment, file);
  return alignment;
}

void write_htk_lab(std::ostream& out, const Alignment& alignment) {
  for (const PhoneInterval& p : alignment.phones) {
    out << std::llround(p.start * kHtkUnitsPerSecond) << ' ' << std::llround(p.end * kHtkUnitsPerSecond) << ' '
        << phone_name(p.phone) << '\n';
  }
}

}  // namespace lipmotion::label_formats
