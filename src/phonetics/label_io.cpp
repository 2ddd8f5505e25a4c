#include "phonetics/label_io.hpp"

#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::phonetics {
namespace fs = std::filesystem;

namespace label_formats {

void IntervalChecker::check(double start, double end, const std::string& where) {
  if (!std::isfinite(start) || !std::isfinite(end)) throw Error(where + ": time is not a finite number", file_);
  if (start < 0.0) throw Error(fmt::format("{}: negative start time {}", where, start), file_);
  if (end > kLatestTime) throw Error(fmt::format("{}: time {} s is beyond any recording", where, end), file_);
  if (!(end > start))
    throw Error(fmt::format("{}: interval ends ({}) before or where it starts ({})", where, end, start), file_);
  if (start < last_end_ - kTimeTolerance)
    throw Error(fmt::format("{}: interval starts at {}, before the previous one ends ({}): intervals must be in "
                            "order and not overlap",
                            where, start, last_end_),
                file_);
  last_end_ = end;
}

void finish(Alignment& alignment, const fs::path& file) {
  if (alignment.phones.empty() && alignment.words.empty()) throw Error("no intervals in the alignment", file);
  double last = 0.0;
  if (!alignment.phones.empty()) last = alignment.phones.back().end;
  if (!alignment.words.empty()) last = std::max(last, alignment.words.back().end);
  if (alignment.duration == 0.0) alignment.duration = last;
  if (alignment.duration > kLatestTime)
    throw Error(fmt::format("duration {} s is beyond any recording", alignment.duration), file);
  if (alignment.duration < last - kTimeTolerance)
    throw Error(fmt::format("duration {} is shorter than the intervals (they end at {})", alignment.duration, last),
                file);
}

bool is_silence_word(std::string_view word) {
  const std::string lower = to_lower(trim(word));
  return lower.empty() || lower == "sil" || lower == "sp" || lower == "<eps>" || lower == "!enter" ||
         lower == "!exit" || lower == "<s>" || lower == "</s>";
}

}  // namespace label_formats

std::optional<AlignmentFormat> alignment_format_for(const fs::path& file) {
  const std::string extension = to_lower(file.extension().string());
  if (extension == ".json") return AlignmentFormat::json;
  if (extension == ".lab") return AlignmentFormat::htk_lab;
  if (extension == ".textgrid") return AlignmentFormat::textgrid;
  if (extension == ".align") return AlignmentFormat::grid_align;
  return std::nullopt;
}

bool can_write(AlignmentFormat format) { return format != AlignmentFormat::grid_align; }

namespace {

Alignment parse_alignment(const std::string& text, AlignmentFormat format, const fs::path& file) {
  switch (format) {
    case AlignmentFormat::json:
      return phonetics::label_formats::read_json(text, file);
    case AlignmentFormat::htk_lab:
      return phonetics::label_formats::read_htk_lab(text, file);
    case AlignmentFormat::textgrid:
      return phonetics::label_formats::read_textgrid(text, file);
    case AlignmentFormat::grid_align:
      return phonetics::label_formats::read_grid_align(text, file);
  }
  throw Error("unsupported alignment format", file);
}

}  // namespace

Alignment read_alignment(const fs::path& file) {
  const auto format = alignment_format_for(file);
  if (!format) throw Error("not an alignment file (expected .json, .lab, .TextGrid or .align)", file);
  return reading(file, [&]() { return parse_alignment(read_text(file), *format, file); });
}

void write_alignment(const fs::path& file, const Alignment& alignment) {
  const auto format = alignment_format_for(file);
  if (!format || !can_write(*format))
    throw UsageError("cannot write alignments in this format (expected .json, .lab or .TextGrid)", file);
  write_atomically(file, [&](std::ostream& out) {
    switch (*format) {
      case AlignmentFormat::json:
        phonetics::label_formats::write_json(out, alignment);
        break;
      case AlignmentFormat::htk_lab:
        phonetics::label_formats::write_htk_lab(out, alignment);
        break;
      case AlignmentFormat::textgrid:
        phonetics::label_formats::write_textgrid(out, alignment);
        break;
      case AlignmentFormat::grid_align:
        break;
    }
  });
}

}  // namespace lipmotion::phonetics
