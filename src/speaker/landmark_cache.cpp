#include "speaker/landmark_cache.hpp"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kHeader = "lipmotion-landmarks";
// Far beyond any clip (a day at 60 fps) and any landmark scheme: a corrupt count allocates nothing.
constexpr std::int64_t kMaxFrames = 24LL * 3600 * 60;
constexpr std::int64_t kMaxPoints = 1024;

}  // namespace

void write_landmarks(const fs::path& file, const ClipLandmarks& frames) {
  Eigen::Index points = 0;
  for (const auto& frame : frames)
    if (frame) points = frame->rows();
  std::string text = fmt::format("{} 1 {} {}\n", kHeader, frames.size(), points);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (!frames[f]) continue;
    if (frames[f]->rows() != points) throw Error("internal error: frames with different numbers of landmarks", file);
    text += std::to_string(f);
    for (Eigen::Index p = 0; p < points; ++p) text += fmt::format(" {} {}", (*frames[f])(p, 0), (*frames[f])(p, 1));
    text += '\n';
  }
  write_text_atomically(file, text);
}

ClipLandmarks read_landmarks(const fs::path& file) {
  const std::string text = read_file(file);
  const std::vector<std::string_view> lines = split(text, '\n');
  const auto fail = [&](std::size_t line, const std::string& what) -> Error {
    return Error(fmt::format("not a landmark cache file: line {}: {}", line + 1, what), file);
  };
  const std::vector<std::string_view> header = split_whitespace(lines.empty() ? std::string_view() : lines.front());
  if (header.size() != 4 || header[0] != kHeader || header[1] != "1")
    throw fail(0, "expected `lipmotion-landmarks 1 FRAMES POINTS`");
  const std::optional<std::int64_t> frames = parse_integer(header[2]), points = parse_integer(header[3]);
  if (!frames || *frames < 0 || *frames > kMaxFrames || !points || *points < 0 || *points > kMaxPoints)
    throw fail(0, "frame or point count out of range");
  ClipLandmarks landmarks(static_cast<std::size_t>(*frames));
  if (text.empty() || text.back() != '\n') throw fail(lines.size() - 1, "truncated (no end of line)");
  for (std::size_t l = 1; l < lines.size(); ++l) {
    if (l + 1 == lines.size() && lines[l].empty()) break;  // after the last end of line
    const std::vector<std::string_view> fields = split_whitespace(lines[l]);
    if (fields.size() != static_cast<std::size_t>(1 + 2 * *points)) throw fail(l, "wrong number of fields");
    const std::optional<std::int64_t> index = parse_integer(fields[0]);
    if (!index || *index < 0 || *index >= *frames || landmarks[static_cast<std::size_t>(*index)])
      throw fail(l, "frame index out of range or repeated");
    face::Points shape(static_cast<Eigen::Index>(*points), 2);
    for (Eigen::Index k = 0; k < 2 * shape.rows(); ++k) {
      const std::optional<double> value = parse_number(fields[static_cast<std::size_t>(1 + k)]);
      if (!value || !std::isfinite(*value)) throw fail(l, "not a finite number");
      shape(k / 2, k % 2) = *value;
    }
    landmarks[static_cast<std::size_t>(*index)] = std::move(shape);
  }
  return landmarks;
}

}  // namespace lipmotion::speaker
