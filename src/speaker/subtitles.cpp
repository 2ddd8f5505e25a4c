#include "speaker/subtitles.hpp"

#include <optional>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
namespace {

// An error line quotes at most this much of the input.
constexpr std::size_t kQuoted = 60;

std::string quoted(std::string_view line) {
  return line.size() <= kQuoted ? std::string(line) : std::string(line.substr(0, kQuoted)) + "…";
}

// "HH:MM:SS,mmm", "MM:SS.mmm" or "HH:MM:SS.mmm": seconds, or none.
std::optional<double> parse_time(std::string_view text) {
  text = trim(text);
  const std::vector<std::string_view> parts = split(text, ':');
  if (parts.size() < 2 || parts.size() > 3) return std::nullopt;
  double seconds = 0;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const auto whole = parse_integer(parts[i]);
    if (!whole || *whole < 0 || (i > 0 && *whole > 59) || parts[i].size() > 6) return std::nullopt;
    seconds = seconds * 60 + double(*whole);
  }
  std::string last(parts.back());
  for (char& c : last)
    if (c == ',') c = '.';
  const std::size_t dot = last.find('.');
  if (dot == std::string::npos || dot != 2 || last.size() < 4 || last.size() > 9) return std::nullopt;
  for (std::size_t i = 0; i < last.size(); ++i)
    if (i != dot && (last[i] < '0' || last[i] > '9')) return std::nullopt;
  const auto rest = parse_number(last);
  if (!rest || *rest >= 60) return std::nullopt;
  return seconds * 60 + *rest;
}

bool is_timing_line(std::string_view line) { return line.find("-->") != std::string_view::npos; }

// "START --> END [settings]".
std::pair<double, double> parse_timing(std::string_view line, std::size_t number, const fs::path& file) {
  const std::size_t arrow = line.find("-->");
  std::string_view end_part = trim(line.substr(arrow + 3));
  if (const std::size_t space = end_part.find_first_of(" \t"); space != std::string_view::npos)
    end_part = end_part.substr(0, space);
  const auto start = parse_time(line.substr(0, arrow));
  const auto end = parse_time(end_part);
  if (!start || !end)
    throw Error(fmt::format("line {}: not a cue timing (START --> END): {}", number, quoted(line)), file);
  if (*end <= *start)
    throw Error(fmt::format("line {}: the cue ends before it starts: {}", number, quoted(line)), file);
  return {*start, *end};
}

// The spoken words of a cue's text: markup, sound descriptions and entities taken out.
std::string spoken_words(std::string_view text) {
  std::string plain;
  char closing = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (closing != 0) {
      if (c == closing) closing = 0;
      continue;
    }
    switch (c) {
      case '<':
        closing = '>';
        continue;
      case '{':
        closing = '}';
        continue;
      case '[':
        closing = ']';
        continue;
      case '(':
        closing = ')';
        continue;
      default:
        break;
    }
    if (c == '&') {
      static constexpr std::pair<std::string_view, char> kEntities[] = {
          {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&nbsp;", ' '}};
      bool replaced = false;
      for (const auto& [entity, character] : kEntities)
        if (text.substr(i, entity.size()) == entity) {
          plain += character;
          i += entity.size() - 1;
          replaced = true;
          break;
        }
      if (replaced) continue;
    }
    plain += c == '\t' ? ' ' : c;
  }
  std::string words;
  for (const std::string_view word : split_whitespace(plain)) {
    if (!words.empty()) words += ' ';
    words += word;
  }
  return words;
}

struct Line {
  std::string_view text;
  std::size_t number;
};

std::vector<Line> lines_of(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // a UTF-8 byte order mark
  std::vector<Line> lines;
  std::size_t number = 0;
  for (std::string_view line : split(text, '\n')) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, ++number});
  }
  return lines;
}

// Cues from the blocks (runs of non-blank lines) of both formats, once headers are skipped: a
// block is an optional identifier line, the timing line, then text lines.
std::vector<Cue> cues_of_blocks(const std::vector<Line>& lines, std::size_t first, const fs::path& file, bool vtt) {
  std::vector<Cue> cues;
  std::size_t i = first;
  while (i < lines.size()) {
    if (trim(lines[i].text).empty()) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < lines.size() && !trim(lines[end].text).empty()) ++end;
    const std::string_view head = trim(lines[i].text);
    const bool skipped_block = vtt && (head.substr(0, 4) == "NOTE" || head == "STYLE" || head == "REGION");
    if (!skipped_block) {
      std::size_t timing = i;
      if (!is_timing_line(lines[timing].text)) ++timing;
      if (timing >= end || !is_timing_line(lines[timing].text))
        throw Error(fmt::format("line {}: a cue without a timing line (START --> END): {}", lines[i].number,
                                quoted(lines[i].text)),
                    file);
      const auto [start, stop] = parse_timing(lines[timing].text, lines[timing].number, file);
      std::string text;
      for (std::size_t k = timing + 1; k < end; ++k) text += std::string(lines[k].text) + " ";
      std::string words = spoken_words(text);
      if (!words.empty()) cues.push_back({start, stop, std::move(words)});
    }
    i = end;
  }
  return cues;
}

}  // namespace

bool is_subtitle_file(const fs::path& path) {
  const std::string ext = to_lower(path.extension().string());
  return ext == ".srt" || ext == ".vtt";
}

std::vector<Cue> parse_srt(std::string_view text, const fs::path& file) {
  return cues_of_blocks(lines_of(text), 0, file, false);
}

std::vector<Cue> parse_vtt(std::string_view text, const fs::path& file) {
  const std::vector<Line> lines = lines_of(text);
  if (lines.empty() || lines.front().text.substr(0, 6) != "WEBVTT" ||
      (lines.front().text.size() > 6 && lines.front().text[6] != ' ' && lines.front().text[6] != '\t'))
    throw Error("line 1: a WebVTT file starts with WEBVTT", file);
  std::size_t first = 1;
  while (first < lines.size() && !trim(lines[first].text).empty()) ++first;  // header lines
  return cues_of_blocks(lines, first, file, true);
}

std::vector<Cue> read_subtitles(const fs::path& file) {
  const std::string text = read_file(file);
  return to_lower(file.extension().string()) == ".vtt" ? parse_vtt(text, file) : parse_srt(text, file);
}

}  // namespace lipmotion::speaker
