#include "face/landmarks.hpp"

#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::face {

Points points_from_vector(const Eigen::VectorXd& v) {
  Points p(v.size() / 2, 2);
  as_vector(p) = v;
  return p;
}

int point_count(PointScheme scheme) {
  return scheme == PointScheme::paper23 ? static_cast<int>(kPaperPointIndices.size()) : kIbugPointCount;
}

PointScheme scheme_for_point_count(int count) {
  if (count == static_cast<int>(kPaperPointIndices.size())) return PointScheme::paper23;
  if (count == kIbugPointCount) return PointScheme::ibug68;
  throw UsageError(fmt::format("a face model has 23 or 68 points, not {}", count));
}

Points select_scheme_points(const Points& shape, PointScheme scheme) {
  if (shape.rows() == point_count(scheme)) return shape;
  if (shape.rows() != kIbugPointCount)
    throw Error(
        fmt::format("cannot take the {}-point scheme from a {}-point shape", point_count(scheme), shape.rows()));
  Points out(kPaperPointIndices.size(), 2);
  for (std::size_t i = 0; i < kPaperPointIndices.size(); ++i) out.row(i) = shape.row(kPaperPointIndices[i]);
  return out;
}

std::array<int, 2> outer_eye_corners(PointScheme scheme) {
  if (scheme == PointScheme::paper23) return {0, 3};
  return {36, 45};
}

Points read_pts(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  std::vector<std::string_view> lines;
  for (auto line : split(text, '\n')) {
    line = trim(line);
    if (!line.empty()) lines.push_back(line);
  }
  const auto fail = [&](const std::string& why) -> Error {
    return Error("not an iBUG .pts landmark file (" + why + ")", path);
  };
  std::size_t at = 0;
  if (at < lines.size() && starts_with_ignoring_case(lines[at], "version")) ++at;
  if (at >= lines.size() || !starts_with_ignoring_case(lines[at], "n_points")) throw fail("no n_points line");
  const auto colon = lines[at].find(':');
  const auto count = colon == std::string_view::npos ? std::nullopt : parse_integer(lines[at].substr(colon + 1));
  if (!count || *count <= 0 || *count > 10000) throw fail("bad n_points");
  ++at;
  if (at >= lines.size() || lines[at] != "{") throw fail("no '{'");
  ++at;
  Points points(*count, 2);
  for (std::int64_t i = 0; i < *count; ++i, ++at) {
    if (at >= lines.size() || lines[at] == "}") throw fail(fmt::format("{} points listed, {} announced", i, *count));
    const auto fields = split_whitespace(lines[at]);
    const auto x = fields.size() == 2 ? parse_number(fields[0]) : std::nullopt;
    const auto y = fields.size() == 2 ? parse_number(fields[1]) : std::nullopt;
    if (!x || !y) throw fail(fmt::format("bad point line '{}'", lines[at]));
    points(i, 0) = *x;
    points(i, 1) = *y;
  }
  if (at >= lines.size() || lines[at] != "}") throw fail("no closing '}'");
  return points;
}

std::string format_pts(const Points& points) {
  std::string out = fmt::format("version: 1\nn_points: {}\n{{\n", points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) out += fmt::format("{:.3f} {:.3f}\n", points(i, 0), points(i, 1));
  out += "}\n";
  return out;
}

void write_pts(const std::filesystem::path& path, const Points& points) {
  write_text_atomically(path, format_pts(points));
}

void write_landmarks_csv(const std::filesystem::path& path, const LandmarkTrack& track) {
  Eigen::Index count = 0;
  for (const auto& f : track.frames)
    if (f) count = f->rows();
  write_atomically(path, [&](std::ostream& out) {
    out << "# fps=" << track.fps.to_string() << "\nframe,t";
    for (Eigen::Index i = 0; i < count; ++i) out << ",x" << i << ",y" << i;
    out << '\n';
    for (std::size_t frame = 0; frame < track.frames.size(); ++frame) {
      out << frame << fmt::format(",{:.3f}", track.fps.frame_time(static_cast<std::int64_t>(frame)));
      const auto& points = track.frames[frame];
      for (Eigen::Index i = 0; i < count; ++i) {
        if (points)
          out << fmt::format(",{:.2f},{:.2f}", (*points)(i, 0), (*points)(i, 1));
        else
          out << ",,";
      }
      out << '\n';
    }
  });
}

LandmarkTrack read_landmarks_csv(const std::filesystem::path& path, FrameRate fps) {
  const std::string text = read_file(path);
  LandmarkTrack track{fps, {}};
  bool header_seen = false;
  std::size_t columns = 0;
  for (auto line : split(text, '\n')) {
    line = trim(line);
    if (line.empty()) continue;
    if (line.front() == '#') {
      const auto kv = trim(line.substr(1));
      if (kv.starts_with("fps=")) track.fps = FrameRate::parse(kv.substr(4));
      continue;
    }
    const auto fields = split(line, ',');
    if (!header_seen) {
      if (fields.size() < 2 || fields[0] != "frame" || fields.size() % 2 != 0)
        throw Error("not a landmarks CSV file (header must be frame,t,x0,y0,…)", path);
      header_seen = true;
      columns = fields.size();
      continue;
    }
    if (fields.size() != columns)
      throw Error(
          fmt::format("landmarks row {} has {} fields, the header {}", track.frames.size(), fields.size(), columns),
          path);
    const std::size_t n = (columns - 2) / 2;
    if (n == 0 || trim(fields[2]).empty()) {
      track.frames.emplace_back();
      continue;
    }
    Points p(n, 2);
    for (std::size_t i = 0; i < 2 * n; ++i) {
      const auto value = parse_number(fields[2 + i]);
      if (!value)
        throw Error(fmt::format("bad number '{}' in landmarks row {}", fields[2 + i], track.frames.size()), path);
      p.data()[i] = *value;
    }
    track.frames.emplace_back(std::move(p));
  }
  if (!header_seen) throw Error("not a landmarks CSV file (no header)", path);
  return track;
}

}  // namespace lipmotion::face
