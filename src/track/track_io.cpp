#include "track/track_io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "phonetics/text_lines.hpp"

namespace lipmotion::track {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kTrackSuffix = ".track.csv";
// Far beyond any face parameter, pixel coordinate or time, and small enough that the squares and
// sums of a training set stay finite.
constexpr double kMaxTrackValue = 1e9;

// One comma-separated row, parsed in place with from_chars: no allocation per number.
class RowParser {
 public:
  RowParser(std::string_view row, const phonetics::LineCursor& lines, const fs::path& file)
      : p_(row.data()), end_(row.data() + row.size()), lines_(lines), file_(file) {}

  std::string_view field(std::string_view what) {
    if (p_ > end_) fail(fmt::format("too few columns (no {})", what));
    const char* comma = static_cast<const char*>(std::memchr(p_, ',', static_cast<std::size_t>(end_ - p_)));
    const char* stop = comma == nullptr ? end_ : comma;
    const std::string_view text(p_, static_cast<std::size_t>(stop - p_));
    p_ = stop + 1;  // past the end when this was the last field
    return text;
  }
  // The number in the next field; `index` >= 0 names feature column y<index> in errors.
  double number(std::string_view what, Eigen::Index index = -1) {
    const std::string_view text = field(what);
    double value = 0.0;
    const char* first = text.data();
    if (!text.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, text.data() + text.size(), value);
    if (ec != std::errc{} || ptr != text.data() + text.size() || text.empty())
      fail(fmt::format("{} '{}' is not a number", column_name(what, index), shorten(text)));
    if (!std::isfinite(value))
      fail(fmt::format("{} is {} (only finite numbers are allowed)", column_name(what, index), shorten(text)));
    if (std::abs(value) > kMaxTrackValue)
      fail(fmt::format("{} = {} is beyond any face feature or time (at most {:g} in magnitude)",
                       column_name(what, index), shorten(text), kMaxTrackValue));
    return value;
  }
  void expect_end() {
    if (p_ <= end_) fail("too many columns");
  }
  static std::string column_name(std::string_view what, Eigen::Index index) {
    return index < 0 ? std::string(what) : fmt::format("{}{}", what, index);
  }
  [[noreturn]] void fail(const std::string& message) const { throw Error(lines_.at(message), file_); }

 private:
  const char* p_;
  const char* end_;
  const phonetics::LineCursor& lines_;
  const fs::path& file_;
};

std::string expected_header(Eigen::Index dim) {
  std::string header = "frame,t,phone";
  for (Eigen::Index k = 0; k < dim; ++k) header += fmt::format(",y{}", k);
  return header;
}

// Number of feature columns of a header line, or nullopt when it is not `frame,t,phone,y0,…`.
std::optional<Eigen::Index> header_dim(std::string_view header) {
  const auto columns = split(header, ',');
  if (columns.size() < 3 || trim(columns[0]) != "frame" || trim(columns[1]) != "t" || trim(columns[2]) != "phone")
    return std::nullopt;
  const auto dim = static_cast<Eigen::Index>(columns.size() - 3);
  for (Eigen::Index k = 0; k < dim; ++k)
    if (trim(columns[static_cast<std::size_t>(k) + 3]) != fmt::format("y{}", k)) return std::nullopt;
  return dim;
}

}  // namespace

namespace {

Track parse_track(const fs::path& file, std::optional<FrameRate> fps) {
  const std::string text = phonetics::read_text(file);
  phonetics::LineCursor lines(text);
  std::string_view line;
  Track track;
  std::optional<FrameRate> file_fps;
  std::optional<Eigen::Index> dim;
  while (lines.next(line)) {
    if (trim(line).empty()) continue;
    if (line.starts_with('#')) {
      const std::string_view comment = trim(line.substr(1));
      const std::size_t eq = comment.find('=');
      if (eq == std::string_view::npos || trim(comment.substr(0, eq)).empty())
        throw Error(lines.at("expected a '# key=value' line"), file);
      const std::string key(trim(comment.substr(0, eq)));
      const std::string value(trim(comment.substr(eq + 1)));
      if (key == "fps") {
        if (file_fps) throw Error(lines.at("a second '# fps=' line"), file);
        try {
          file_fps = FrameRate::parse(value);
        } catch (const Error&) {
          throw Error(lines.at("invalid frame rate '" + shorten(value) + "' (expected e.g. 25 or 30000/1001)"), file);
        }
      } else {
        track.metadata.emplace_back(key, value);
      }
      continue;
    }
    dim = header_dim(line);
    if (!dim) throw Error(lines.at("expected the header 'frame,t,phone,y0,y1,…' (is this a *.track.csv file?)"), file);
    break;
  }
  if (!dim) throw Error("no header line 'frame,t,phone,…' (truncated file?)", file);
  if (file_fps && fps && !(*file_fps == *fps))
    throw Error(fmt::format("the file says fps={} but {} was asked for", file_fps->to_string(), fps->to_string()),
                file);
  if (!file_fps && !fps) throw Error("no frame rate: add a '# fps=25' line or give the frame rate", file);
  track.fps = file_fps ? *file_fps : *fps;
  const double time_tolerance = std::min(1e-3, 0.25 * track.fps.frame_duration());

  const std::size_t expected_rows = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  std::vector<double> values;
  values.reserve(expected_rows * static_cast<std::size_t>(*dim));
  track.phones.reserve(expected_rows);
  while (lines.next(line)) {
    if (line.empty()) continue;
    if (line.starts_with('#')) throw Error(lines.at("'# key=value' lines must come before the header"), file);
    RowParser row(line, lines, file);
    const std::size_t frame = track.phones.size();
    const std::string_view frame_text = row.field("frame");
    std::size_t frame_number = 0;
    const auto [ptr, ec] = std::from_chars(frame_text.data(), frame_text.data() + frame_text.size(), frame_number);
    if (ec != std::errc{} || ptr != frame_text.data() + frame_text.size() || frame_text.empty())
      row.fail(fmt::format("frame '{}' is not a frame number", shorten(frame_text)));
    if (frame_number != frame)
      row.fail(fmt::format("frame {} where frame {} was expected (frames count 0, 1, 2 …)", frame_number, frame));
    const double t = row.number("t");
    const double expected_t = track.fps.frame_time(static_cast<std::int64_t>(frame));
    if (std::abs(t - expected_t) > time_tolerance)
      row.fail(
          fmt::format("t = {} but frame {} at {} fps starts at {:.6f}", t, frame, track.fps.to_string(), expected_t));
    const std::string_view label = row.field("phone");
    const auto phone = phonetics::find_phone(label);
    if (!phone) row.fail(fmt::format("unknown phone label '{}'", shorten(label)));
    track.phones.push_back(*phone);
    for (Eigen::Index k = 0; k < *dim; ++k) values.push_back(row.number("y", k));
    row.expect_end();
  }
  if (track.phones.empty()) throw Error("no frames after the header (truncated file?)", file);
  track.features = Eigen::Map<const FeatureMatrix>(values.data(), static_cast<Eigen::Index>(track.phones.size()), *dim);
  return track;
}

}  // namespace

Track read_track(const fs::path& file, std::optional<FrameRate> fps) {
  return reading(file, [&]() { return parse_track(file, fps); });
}

TrackWriter::TrackWriter(std::ostream& out, FrameRate fps, Eigen::Index dim, const TrackMetadata& metadata)
    : out_(out), fps_(fps), dim_(dim) {
  if (dim < 0) throw Error("a track cannot have a negative number of features");
  std::string head = "# fps=" + fps.to_string() + "\n";
  for (const auto& [key, value] : metadata) {
    if (key.empty() || key == "fps" || key.find_first_of("=\n\r") != std::string::npos ||
        value.find_first_of("\n\r") != std::string::npos)
      throw Error("invalid track metadata '" + key + "=" + value + "'");
    head += "# " + key + "=" + value + "\n";
  }
  head += expected_header(dim) + "\n";
  out_.write(head.data(), static_cast<std::streamsize>(head.size()));
  row_.reserve(static_cast<std::size_t>(32 + 25 * dim));
}

void TrackWriter::write(std::size_t frame, phonetics::PhoneId phone, const double* features) {
  if (frame != next_frame_)
    throw Error(fmt::format("track frame {} written where frame {} was due", frame, next_frame_));
  char buffer[64];
  row_.clear();
  auto append = [&](const std::to_chars_result& result) { row_.append(buffer, result.ptr); };
  append(std::to_chars(buffer, buffer + sizeof buffer, frame));
  row_ += ',';
  append(std::to_chars(buffer, buffer + sizeof buffer, fps_.frame_time(static_cast<std::int64_t>(frame)),
                       std::chars_format::fixed, 6));
  row_ += ',';
  row_ += phonetics::phone_name(phone);
  for (Eigen::Index k = 0; k < dim_; ++k) {
    if (!std::isfinite(features[k])) throw Error(fmt::format("feature y{} of track frame {} is not finite", k, frame));
    row_ += ',';
    append(std::to_chars(buffer, buffer + sizeof buffer, features[k]));
  }
  row_ += '\n';
  out_.write(row_.data(), static_cast<std::streamsize>(row_.size()));
  ++next_frame_;
}

void write_track(const fs::path& file, const Track& track) {
  if (static_cast<Eigen::Index>(track.phones.size()) != track.features.rows())
    throw Error(fmt::format("cannot write a track of {} phones and {} feature rows", track.phones.size(),
                            track.features.rows()),
                file);
  write_atomically(file, [&](std::ostream& out) {
    TrackWriter writer(out, track.fps, track.dim(), track.metadata);
    for (std::size_t frame = 0; frame < track.frames(); ++frame)
      writer.write(frame, track.phones[frame], track.features.row(static_cast<Eigen::Index>(frame)).data());
  });
}

std::vector<fs::path> expand_track_paths(const std::vector<fs::path>& paths) {
  std::vector<fs::path> files;
  for (const fs::path& path : paths) {
    std::error_code ec;
    if (!fs::is_directory(path, ec)) {
      files.push_back(path);
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& entry : fs::directory_iterator(path, ec))
      if (entry.is_regular_file() && entry.path().filename().string().ends_with(kTrackSuffix))
        found.push_back(entry.path());
    if (ec) throw Error("cannot list folder: " + ec.message(), path);
    if (found.empty()) throw Error("no *.track.csv files in this folder", path);
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

std::vector<Track> read_tracks(const std::vector<fs::path>& paths, std::optional<FrameRate> fps) {
  const std::vector<fs::path> files = expand_track_paths(paths);
  std::vector<Track> tracks(files.size());
  parallel_for(files.size(), [&](std::size_t i) { tracks[i] = read_track(files[i], fps); });
  return tracks;
}

}  // namespace lipmotion::track
