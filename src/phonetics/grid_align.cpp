// GRID corpus word alignments: `start end word`, times in 1/25000 s; "sil" and "sp" are silence.
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::phonetics::label_formats {
namespace fs = std::filesystem;
namespace {
constexpr double kGridUnitsPerSecond = 25000.0;
}

Alignment read_grid_align(std::string_view text, const fs::path& file) {
  Alignment alignment;
  IntervalChecker checker(file);
  LineCursor lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const auto fields = split_whitespace(line);
    if (fields.empty()) continue;
    if (fields.size() != 3) throw Error(lines.at("expected 'start end word' (times in 1/25000 s)"), file);
    const auto start = parse_integer(fields[0]);
    const auto end = parse_integer(fields[1]);
    if (!start || !end)
      throw Error(
          lines.at("times must be integers in 1/25000 s, got '" + shorten(fields[0]) + " " + shorten(fields[1]) + "'"),
          file);
    const double start_s = static_cast<double>(*start) / kGridUnitsPerSecond;
    const double end_s = static_cast<double>(*end) / kGridUnitsPerSecond;
    checker.check(start_s, end_s, lines.where());
    const std::string word = to_lower(fields[2]);
    if (is_silence_word(word)) {
      alignment.phones.push_back({kSilence, start_s, end_s});
    } else {
      alignment.words.push_back({word, start_s, end_s, {}});
    }
  }
  finish(alignment, file);
  return alignment;
}

}  // namespace lipmotion::phonetics::label_formats
