#include "face/render.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "track/track_io.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

namespace {

// The closed loop of the mesh's boundary edges (the edges of one triangle only).
std::vector<int> boundary_loop(const std::vector<Triangle>& triangles, int point_count) {
  std::map<std::pair<int, int>, int> uses;
  for (const Triangle& t : triangles)
    for (int e = 0; e < 3; ++e) ++uses[{std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])}];
  std::vector<std::vector<int>> neighbours(static_cast<std::size_t>(point_count));
  std::size_t edges = 0;
  for (const auto& [edge, count] : uses)
    if (count == 1) {
      neighbours[std::size_t(edge.first)].push_back(edge.second);
      neighbours[std::size_t(edge.second)].push_back(edge.first);
      ++edges;
    }
  std::vector<int> loop;
  for (int v = 0; v < point_count && loop.empty(); ++v)
    if (!neighbours[std::size_t(v)].empty()) loop.push_back(v);
  for (const auto& n : neighbours)
    if (!n.empty() && n.size() != 2) throw Error("the face mesh's boundary is not a simple loop");
  for (int previous = -1;;) {
    const auto& n = neighbours[std::size_t(loop.back())];
    const int next = n[0] != previous ? n[0] : n[1];
    if (next == loop.front()) break;
    previous = loop.back();
    loop.push_back(next);
    if (loop.size() > edges) break;
  }
  if (loop.size() != edges) throw Error("the face mesh's boundary is not one loop");
  return loop;
}

// The points of the jaw line (iBUG 0..16), whose boundary edges meet the backdrop.
bool on_jaw_line(PointScheme scheme, int point) {
  const int ibug = scheme == PointScheme::paper23 ? kPaperPointIndices[std::size_t(point)] : point;
  return ibug <= 16;
}

// Distance from p to segment ab, and the segment's nearest point.
double distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                           Eigen::Vector2d& nearest) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  nearest = a + t * ab;
  return (p - nearest).norm();
}

struct Segment {
  Eigen::Vector2d a, b;
};

double distance_to_segments(const Eigen::Vector2d& p, const std::vector<Segment>& segments, Eigen::Vector2d& nearest) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d q;
  for (const Segment& s : segments) {
    const double d = distance_to_segment(p, s.a, s.b, q);
    if (d < best) best = d, nearest = q;
  }
  return best;
}

// For each texture pixel within `width` of the jaw-side boundary, the first pixel straight inside
// it that is `width` or more from that boundary.
std::vector<std::pair<int, int>> rim_sources(const AamModel& model, const std::vector<int>& loop, double width) {
  const PiecewiseAffineWarp& warp = model.warp();
  const Points& reference = warp.reference();
  std::vector<Segment> jaw_side;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const int a = loop[i], b = loop[(i + 1) % loop.size()];
    if (on_jaw_line(model.scheme, a) || on_jaw_line(model.scheme, b))
      jaw_side.push_back({reference.row(a).transpose(), reference.row(b).transpose()});
  }
  const Eigen::Vector2d centre = reference.colwise().mean().transpose();
  std::vector<std::pair<int, int>> sources;
  Eigen::Vector2d nearest, ignored;
  for (int k = 0; k < warp.pixel_count(); ++k) {
    const Eigen::Vector2d p(warp.pixel_x(k), warp.pixel_y(k));
    const double d = distance_to_segments(p, jaw_side, nearest);
    if (d >= width) continue;
    const Eigen::Vector2d inward =
        d > 1e-9 ? Eigen::Vector2d((p - nearest) / d) : Eigen::Vector2d((centre - p).normalized());
    for (double step = width - d; step < 3 * width; step += 0.5) {
      const Eigen::Vector2d s = p + step * inward;
      const int x = int(std::lround(s.x())), y = int(std::lround(s.y()));
      if (x < 0 || y < 0 || x >= warp.width() || y >= warp.height()) break;
      const int source = warp.pixel_index(x, y);
      if (source < 0) break;
      if (distance_to_segments(Eigen::Vector2d(x, y), jaw_side, ignored) >= width) {
        sources.emplace_back(k, source);
        break;
      }
    }
  }
  return sources;
}

}  // namespace

bool inside_outline(const Points& points, const std::vector<int>& loop, double x, double y) {
  bool inside = false;
  for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    const double xi = points(loop[i], 0), yi = points(loop[i], 1), xj = points(loop[j], 0), yj = points(loop[j], 1);
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

FaceRenderer::FaceRenderer(const AamModel& model, bool blend_edge)
    : model_(model),
      texture_(model.texture_size()),
      blend_edge_(blend_edge),
      outline_(boundary_loop(model.triangles, model.point_total())) {
  if (blend_edge_) rim_sources_ = rim_sources(model, outline_, kRimFraction * model.warp().width());
}

void FaceRenderer::draw(const Eigen::VectorXd& combined, const Similarity& pose, double gain, double bias,
                        RgbImage& target) {
  if (combined.size() != model_.parameter_count())
    throw Error(fmt::format("the track has {} parameters per frame, the face model {}", combined.size(),
                            model_.parameter_count()));
  model_.texture_of(combined, texture_.data());
  texture_.array() = texture_.array() * float(gain) + float(bias);
  points_ = model_.image_points(model_.shape_params_of(combined), pose);
  if (!blend_edge_) {
    model_.warp().draw(texture_.data(), points_, target, buffer_);
    return;
  }
  const Box box = box_around_outline(target);
  draw_rim_nearest_target(box, target);
  feather(box, target);
}

FaceRenderer::Box FaceRenderer::box_around_outline(const RgbImage& target) const {
  double x0 = points_(outline_[0], 0), x1 = x0, y0 = points_(outline_[0], 1), y1 = y0;
  for (int v : outline_) {
    x0 = std::min(x0, points_(v, 0)), x1 = std::max(x1, points_(v, 0));
    y0 = std::min(y0, points_(v, 1)), y1 = std::max(y1, points_(v, 1));
  }
  const double margin = kFeatherPixels + 2;
  return {std::max(0, int(std::floor(x0 - margin))), std::max(0, int(std::floor(y0 - margin))),
          std::min(target.width - 1, int(std::ceil(x1 + margin))),
          std::min(target.height - 1, int(std::ceil(y1 + margin)))};
}

void FaceRenderer::draw_rim_nearest_target(const Box& box, RgbImage& target) {
  const auto copy_box = [&](std::vector<std::uint8_t>& to) {
    to.clear();
    for (int y = box.y0; y <= box.y1; ++y) to.insert(to.end(), target.at(box.x0, y), target.at(box.x1, y) + 3);
  };
  copy_box(under_);
  model_.warp().draw(texture_.data(), points_, target, buffer_);
  copy_box(as_modelled_);
  for (int y = box.y0, i = 0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x, i += 3) std::copy_n(under_.data() + i, 3, target.at(x, y));
  for (const auto& [rim, source] : rim_sources_) texture_.segment<3>(3 * rim) = texture_.segment<3>(3 * source);
  model_.warp().draw(texture_.data(), points_, target, buffer_);
  // Along the line from the inner texture to the modelled rim, the point nearest the target.
  for (int y = box.y0, i = 0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x, i += 3) {
      std::uint8_t* drawn = target.at(x, y);
      const std::uint8_t* modelled = as_modelled_.data() + i;
      const std::uint8_t* under = under_.data() + i;
      int along = 0, length2 = 0;
      for (int c = 0; c < 3; ++c) {
        const int step = int(modelled[c]) - int(drawn[c]);
        along += (int(under[c]) - int(drawn[c])) * step;
        length2 += step * step;
      }
      if (length2 == 0 || along <= 0) continue;
      const float t = along >= length2 ? 1.f : float(along) / float(length2);
      for (int c = 0; c < 3; ++c) drawn[c] = to_byte(float(drawn[c]) + t * (float(modelled[c]) - float(drawn[c])));
    }
}

void FaceRenderer::feather(const Box& box, RgbImage& target) const {
  constexpr double w = kFeatherPixels;
  Eigen::Vector2d nearest, q;
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x) {
      const Eigen::Vector2d p(x, y);
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < outline_.size(); ++i) {
        const int a = outline_[i], b = outline_[(i + 1) % outline_.size()];
        const double di = distance_to_segment(p, points_.row(a).transpose(), points_.row(b).transpose(), q);
        if (di < d) d = di, nearest = q;
      }
      if (d >= w || d < 1e-9 || inside_outline(points_, outline_, x, y)) continue;
      // The face's colour just inside the outline, fading out with the distance from it.
      const Eigen::Vector2d s = nearest + (nearest - p) * (1.5 / d);
      if (!inside_outline(points_, outline_, s.x(), s.y())) continue;
      const int sx = std::clamp(int(std::lround(s.x())), 0, target.width - 1);
      const int sy = std::clamp(int(std::lround(s.y())), 0, target.height - 1);
      const float alpha = float(1 - d / w);
      const std::uint8_t* face = target.at(sx, sy);
      std::uint8_t* out = target.at(x, y);
      for (int c = 0; c < 3; ++c) out[c] = to_byte(alpha * float(face[c]) + (1 - alpha) * float(out[c]));
    }
}

RenderReport render_to_file(const RenderRequest& request) {
  std::vector<fs::path> inputs = {request.track, request.model};
  for (const auto& p : {request.background, request.audio, request.pose})
    if (!p.empty()) inputs.push_back(p);
  ensure_not_an_input(request.output, inputs);
  request.video.validate();
  check_max_duration_option(request.max_duration);
  const AamModel model = AamModel::load(request.model);
  const track::Track track = track::read_track(request.track);
  if (track.frames() == 0) throw Error("the track has no frames", request.track);
  check_duration(track.fps.frame_time(static_cast<std::int64_t>(track.frames())), request.max_duration, request.track);
  check_made_for(track, model, request.model, request.track);
  if (track.dim() != model.parameter_count())
    throw Error(fmt::format("has {} parameters per frame but the face model {} has {}", track.dim(),
                            request.model.filename().string(), model.parameter_count()),
                request.track);

  RenderReport report;
  std::vector<FramePose> poses;
  if (!request.pose.empty()) {
    poses = read_poses(request.pose);
    report.pose_source = request.pose.string();
  } else if (!request.background.empty()) {
    poses = track_video(request.background, model, request.background_fit).poses;
    report.pose_source = "the face model fitted to " + request.background.string();
  } else {
    poses = {FramePose{true, model.mean_frame_pose, model.mean_gain, model.mean_bias, 0}};
    report.pose_source = "the model's mean frame";
  }

  std::optional<media::VideoDecoder> background;
  RgbImage canvas;
  media::VideoFrame frame;
  bool background_left = false;
  if (!request.background.empty()) {
    background.emplace(request.background);
    background_left = background->next_frame(frame);
  }
  const int width = background ? background->width() : model.mean_frame.width;
  const int height = background ? background->height() : model.mean_frame.height;
  media::VideoWriter writer(request.output, width, height, track.fps, request.video);
  if (!request.audio.empty()) {
    media::AudioClip clip = media::decode_audio(request.audio, 48000);
    writer.set_audio(std::move(clip.samples), clip.sample_rate);
  }
  FaceRenderer renderer(model);
  canvas = background ? RgbImage(width, height) : model.mean_frame;
  for (std::size_t f = 0; f < track.frames(); ++f) {
    if (background) {
      // A background shorter than the track holds its last frame (next_frame leaves it in place).
      if (f > 0 && background_left) background_left = background->next_frame(frame);
      canvas.pixels.assign(frame.rgb.begin(), frame.rgb.end());
    } else {
      canvas.pixels = model.mean_frame.pixels;
    }
    const FramePose& pose = poses[std::min(f, poses.size() - 1)];
    renderer.draw(track.features.row(Eigen::Index(f)).transpose(), pose.pose, pose.gain, pose.bias, canvas);
    writer.write_frame(canvas.pixels.data(), std::ptrdiff_t(canvas.width) * 3);
  }
  writer.finish();
  report.frames = track.frames();
  return report;
}

}  // namespace lipmotion::face
