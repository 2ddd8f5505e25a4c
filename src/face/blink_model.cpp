#include "face/blink_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "face/annotate.hpp"
#include "face/json_document.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

double eye_aspect_ratio(const Points& p) {
  auto distance = [&](int i, int j) { return (p.row(i) - p.row(j)).norm(); };
  auto eye = [&](int first) {
    return (distance(first + 1, first + 5) + distance(first + 2, first + 4)) / (2 * distance(first, first + 3));
  };
  return (eye(36) + eye(42)) / 2;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// 1 − ratio / the median ratio (NaN stays NaN); all NaN when no frame has a face.
std::vector<double> closures_of(std::span<const double> ratios) {
  std::vector<double> valid;
  for (double r : ratios)
    if (std::isfinite(r)) valid.push_back(r);
  std::vector<double> closure(ratios.size(), kNaN);
  if (valid.empty()) return closure;
  std::nth_element(valid.begin(), valid.begin() + std::ptrdiff_t(valid.size() / 2), valid.end());
  const double open = valid[valid.size() / 2];
  if (!(open > 0)) return closure;
  for (std::size_t t = 0; t < ratios.size(); ++t)
    if (std::isfinite(ratios[t])) closure[t] = 1 - ratios[t] / open;
  return closure;
}

// The blink's length in frames between the two points where its closure crosses half its depth,
// linearly interpolated (the frames just outside it are closed by less than kBlinkEdgeClosure).
double half_depth_frames(const std::vector<double>& closure, const Blink& blink) {
  const double half = blink.depth / 2;
  std::size_t left = blink.deepest, right = blink.deepest;
  while (left > blink.start && closure[left - 1] >= half) --left;
  while (right + 1 < blink.end && closure[right + 1] >= half) ++right;
  auto crossing = [&](std::size_t outside, std::size_t inside) {
    const double span = closure[inside] - closure[outside];
    return span > 0 ? (half - closure[outside]) / span : 0.0;
  };
  const double before = double(left - 1) + crossing(left - 1, left);
  const double after = double(right + 1) - crossing(right + 1, right);
  return after - before;
}

// The nearest frame to the blink, before it or else after it, within kOpenSearch frames, that is
// open (closure below kBlinkEdgeClosure); the frame count when there is none.
constexpr std::size_t kOpenSearch = 10;
std::size_t open_frame_near(const std::vector<double>& closure, const Blink& blink) {
  for (std::size_t d = 1; d <= kOpenSearch; ++d) {
    if (blink.start >= d && std::abs(closure[blink.start - d]) < kBlinkEdgeClosure) return blink.start - d;
    const std::size_t after = blink.end - 1 + d;
    if (after < closure.size() && std::abs(closure[after]) < kBlinkEdgeClosure) return after;
  }
  return closure.size();
}

// dlib's nose (27–35) and eye corners: points a blink does not move.
Points stable_points(const Points& ibug68) {
  Points stable(13, 2);
  for (int i = 0; i < 9; ++i) stable.row(i) = ibug68.row(27 + i);
  const int corners[] = {36, 39, 42, 45};
  for (int i = 0; i < 4; ++i) stable.row(9 + i) = ibug68.row(corners[i]);
  return stable;
}

// The feathered ellipse over one eye and the lid above it: 1 within kSolid of its radius, falling
// smoothly to 0 at its edge. Its axes are multiples of half the eye's width.
constexpr double kMaskHalfWidth = 1.5, kMaskHalfHeight = 1.2, kMaskRaise = 0.2, kSolid = 0.6;
struct EyeEllipse {
  double cx, cy, ax, ay;
  double weight(double x, double y) const {
    const double r = std::hypot((x - cx) / ax, (y - cy) / ay);
    if (r >= 1) return 0;
    if (r <= kSolid) return 1;
    const double u = (1 - r) / (1 - kSolid);
    return u * u * (3 - 2 * u);
  }
};
EyeEllipse ellipse_of_eye(const Points& p, int first) {
  const Eigen::RowVector2d centre = p.middleRows(first, 6).colwise().mean();
  const double half_width = (p.row(first + 3) - p.row(first)).norm() / 2;
  return {centre.x(), centre.y() - kMaskRaise * half_width, kMaskHalfWidth * half_width, kMaskHalfHeight * half_width};
}

}  // namespace

std::vector<Blink> detect_blinks(std::span<const double> ratios, FrameRate fps) {
  const std::vector<double> c = closures_of(ratios);
  const std::size_t n = c.size();
  const std::size_t max_frames = std::size_t(std::floor(kMaxBlinkSeconds * fps.value()));
  std::vector<Blink> blinks;
  for (std::size_t t = 0; t < n;) {
    if (!(c[t] >= kBlinkClosure)) {
      ++t;
      continue;
    }
    const std::size_t run_start = t;
    while (t < n && c[t] >= kBlinkClosure) ++t;
    const std::size_t run_end = t;
    std::size_t start = run_start, end = run_end;
    while (start > 0 && c[start - 1] >= kBlinkEdgeClosure) --start;
    while (end < n && c[end] >= kBlinkEdgeClosure) ++end;
    t = end;
    const bool bounded = start > 0 && end < n && std::isfinite(c[start - 1]) && std::isfinite(c[end]);
    if (!bounded || run_end - run_start > max_frames) continue;
    const auto deepest = std::size_t(
        std::max_element(c.begin() + std::ptrdiff_t(run_start), c.begin() + std::ptrdiff_t(run_end)) - c.begin());
    if (c[deepest] >= kBlinkDepth) blinks.push_back({start, deepest, end, c[deepest]});
  }
  return blinks;
}

BlinkPatchFrame::BlinkPatchFrame(const AamModel& aam, const fs::path& aam_path, DlibLandmarker& landmarker)
    : aam_(aam) {
  const auto points = landmarker.detect_and_predict(aam.mean_frame.view());
  if (!points) throw Error("dlib finds no face in the face model's mean frame", aam_path);
  stable_points_ = stable_points(*points);
  const EyeEllipse eyes[] = {ellipse_of_eye(*points, 36), ellipse_of_eye(*points, 42)};
  double left = 1e300, right = -1e300, top = 1e300, bottom = -1e300;
  for (const EyeEllipse& e : eyes)
    left = std::min(left, e.cx - e.ax), right = std::max(right, e.cx + e.ax), top = std::min(top, e.cy - e.ay),
    bottom = std::max(bottom, e.cy + e.ay);
  x0_ = std::clamp(int(std::floor(left)), 0, aam.mean_frame.width - 2);
  y0_ = std::clamp(int(std::floor(top)), 0, aam.mean_frame.height - 2);
  const int x1 = std::clamp(int(std::ceil(right)), x0_ + 1, aam.mean_frame.width - 1);
  const int y1 = std::clamp(int(std::ceil(bottom)), y0_ + 1, aam.mean_frame.height - 1);
  width_ = x1 - x0_ + 1, height_ = y1 - y0_ + 1;
  mask_.assign(std::size_t(width_) * std::size_t(height_), 0.f);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x)
      mask_[std::size_t(y) * std::size_t(width_) + std::size_t(x)] =
          float(std::max(eyes[0].weight(x0_ + x, y0_ + y), eyes[1].weight(x0_ + x, y0_ + y)));
}

void BlinkPatchFrame::add_difference(const EyeFrame& closed, const EyeFrame& open, std::vector<double>& sum) const {
  const Similarity to_closed = fit_similarity(stable_points_, stable_points(closed.points));
  const Similarity to_open = fit_similarity(stable_points_, stable_points(open.points));
  const ImageView closed_pixels = closed.pixels.view(), open_pixels = open.pixels.view();
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      const Eigen::Vector2d at(x0_ + x, y0_ + y);
      const Eigen::Vector2d c = to_closed.apply(at), o = to_open.apply(at);
      float closed_rgb[3], open_rgb[3];
      sample_bilinear(closed_pixels, float(c.x() - closed.x0), float(c.y() - closed.y0), closed_rgb);
      sample_bilinear(open_pixels, float(o.x() - open.x0), float(o.y() - open.y0), open_rgb);
      double* total = sum.data() + (std::size_t(y) * std::size_t(width_) + std::size_t(x)) * 3;
      for (int k = 0; k < 3; ++k) total[k] += double(closed_rgb[k] - open_rgb[k]);
    }
}

namespace {

// The frame's pixels around the eyes of `points` (EyeFrame).
EyeFrame crop_eyes(const ImageView& frame, std::size_t index, const Points& points) {
  const Eigen::MatrixXd eyes = points.middleRows(36, 12);
  const double eye_width = std::max((points.row(39) - points.row(36)).norm(), (points.row(45) - points.row(42)).norm());
  const double margin = kCropMargin * eye_width;
  const Eigen::RowVector2d low = eyes.colwise().minCoeff(), high = eyes.colwise().maxCoeff();
  EyeFrame crop;
  crop.index = index;
  crop.points = points;
  crop.x0 = std::clamp(int(std::floor(low.x() - margin)), 0, frame.width - 2);
  crop.y0 = std::clamp(int(std::floor(low.y() - margin)), 0, frame.height - 2);
  const int x1 = std::clamp(int(std::ceil(high.x() + margin)), crop.x0 + 1, frame.width - 1);
  const int y1 = std::clamp(int(std::ceil(high.y() + margin)), crop.y0 + 1, frame.height - 1);
  crop.pixels = RgbImage(x1 - crop.x0 + 1, y1 - crop.y0 + 1);
  for (int y = 0; y < crop.pixels.height; ++y)
    std::copy_n(frame.at(crop.x0, crop.y0 + y), std::size_t(crop.pixels.width) * 3, crop.pixels.at(0, y));
  return crop;
}

}  // namespace

ClipEyes observe_eyes(const fs::path& video, DlibLandmarker& landmarker, int detect_every) {
  ClipEyes eyes;
  eyes.fps = media::VideoDecoder(video).frame_rate();
  const std::vector<std::optional<Points>> landmarks = dlib_landmarks_of_video(video, landmarker, detect_every);
  for (const auto& points : landmarks) eyes.ratios.push_back(points ? eye_aspect_ratio(*points) : kNaN);
  eyes.blinks = detect_blinks(eyes.ratios, eyes.fps);
  const std::vector<double> closure = closures_of(eyes.ratios);
  // Each blink's deepest frame and an open frame beside it, decoded again (only their eyes kept).
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::map<std::size_t, EyeFrame> frames;
  for (const Blink& blink : eyes.blinks) {
    const std::size_t open = open_frame_near(closure, blink);
    if (open == closure.size() || !landmarks[open]) continue;
    pairs.emplace_back(blink.deepest, open);
    frames.try_emplace(blink.deepest);
    frames.try_emplace(open);
  }
  if (pairs.empty()) return eyes;
  media::VideoDecoder decoder(video);
  for (media::VideoFrame frame; decoder.next_frame(frame);) {
    const auto index = std::size_t(frame.index);
    const auto wanted = frames.find(index);
    if (wanted != frames.end() && index < landmarks.size() && landmarks[index])
      wanted->second = crop_eyes(view_of(frame), index, *landmarks[index]);
  }
  for (const auto& [deepest, open] : pairs)
    if (!frames[deepest].pixels.empty() && !frames[open].pixels.empty())
      eyes.closed_and_open.emplace_back(frames[deepest], frames[open]);
  return eyes;
}

namespace {

// The blinks' closures divided by their depths, aligned on their deepest frames (of the clips at
// `fps`): the median at
// each frame (the typical blink, not widened by the few long closures), clipped to [0, 1] with
// its peak at 1, trimmed to where it is above kBlinkEdgeClosure and given an open frame at each end.
std::vector<double> median_closure_profile(const std::vector<ClipEyes>& clips, FrameRate fps) {
  const auto reach = std::ptrdiff_t(std::ceil(kMaxBlinkSeconds * fps.value()));
  std::vector<std::vector<double>> at(std::size_t(2 * reach + 1));
  for (const ClipEyes& clip : clips) {
    if (!(clip.fps == fps)) continue;
    const std::vector<double> closure = closures_of(clip.ratios);
    for (const Blink& blink : clip.blinks)
      for (std::ptrdiff_t d = -reach; d <= reach; ++d) {
        const std::ptrdiff_t t = std::ptrdiff_t(blink.deepest) + d;
        if (t >= 0 && t < std::ptrdiff_t(closure.size()) && std::isfinite(closure[std::size_t(t)]))
          at[std::size_t(d + reach)].push_back(closure[std::size_t(t)] / blink.depth);
      }
  }
  std::vector<double> median(at.size(), 0.0);
  for (std::size_t i = 0; i < at.size(); ++i) {
    if (at[i].empty()) continue;
    std::nth_element(at[i].begin(), at[i].begin() + std::ptrdiff_t(at[i].size() / 2), at[i].end());
    median[i] = std::clamp(at[i][at[i].size() / 2], 0.0, 1.0);
  }
  const double peak = *std::max_element(median.begin(), median.end());
  for (double& m : median) m /= peak;
  std::size_t first = std::size_t(reach), last = std::size_t(reach);
  while (first > 0 && median[first - 1] >= kBlinkEdgeClosure) --first;
  while (last + 1 < median.size() && median[last + 1] >= kBlinkEdgeClosure) ++last;
  std::vector<double> profile{0.0};
  profile.insert(profile.end(), median.begin() + std::ptrdiff_t(first), median.begin() + std::ptrdiff_t(last) + 1);
  profile.push_back(0.0);
  return profile;
}

double log_gamma_density(double x, double shape, double scale) {
  return (shape - 1) * std::log(x) - x / scale - std::lgamma(shape) - shape * std::log(scale);
}

// The gamma shape (mean fixed at `mean`) of greatest likelihood for intervals seen between blinks
// of one clip: in a clip of length T an interval x is seen with density ∝ f(x) (T − x), so each
// is weighed against the integral of that over [0, T]. Searched over [kMinShape, kMaxShape]; 1
// (a Poisson process) when fewer than kMinimumIntervals were seen.
constexpr double kMinShape = 1, kMaxShape = 8, kShapeStep = 0.05;
constexpr std::size_t kMinimumIntervals = 3;
double most_likely_interval_shape(const std::vector<std::pair<double, double>>& intervals_in_clips, double mean) {
  if (intervals_in_clips.size() < kMinimumIntervals) return 1;
  auto log_likelihood = [&](double shape) {
    const double scale = mean / shape;
    double total = 0;
    for (const auto& [x, clip_seconds] : intervals_in_clips) {
      constexpr int kSteps = 400;
      double seen = 0;
      for (int i = 1; i <= kSteps; ++i) {
        const double u = clip_seconds * (i - 0.5) / kSteps;
        seen += std::exp(log_gamma_density(u, shape, scale)) * (clip_seconds - u);
      }
      seen *= clip_seconds / kSteps;
      total += log_gamma_density(x, shape, scale) + std::log(clip_seconds - x) - std::log(seen);
    }
    return total;
  };
  double best = kMinShape, best_likelihood = log_likelihood(kMinShape);
  for (double shape = kMinShape + kShapeStep; shape <= kMaxShape + 1e-9; shape += kShapeStep) {
    const double l = log_likelihood(shape);
    if (l > best_likelihood) best = shape, best_likelihood = l;
  }
  return best;
}

// The frame rate most of the clips with a face have (of rates tied, the one that got there first).
FrameRate most_common_rate(const std::vector<ClipEyes>& clips) {
  std::map<std::string, std::size_t> clips_at;
  FrameRate most = clips.empty() ? FrameRate() : clips.front().fps;
  std::size_t most_clips = 0;
  for (const ClipEyes& clip : clips) {
    if (std::none_of(clip.ratios.begin(), clip.ratios.end(), [](double r) { return std::isfinite(r); })) continue;
    if (const std::size_t n = ++clips_at[clip.fps.to_string()]; n > most_clips) most = clip.fps, most_clips = n;
  }
  return most;
}

}  // namespace

BlinkModel BlinkModel::learn(const std::vector<ClipEyes>& clips, const BlinkPatchFrame& frame) {
  BlinkModel model;
  model.fps = most_common_rate(clips);
  std::vector<double> durations;
  std::vector<std::pair<double, double>> intervals;
  std::vector<double> difference(std::size_t(frame.width_) * std::size_t(frame.height_) * 3, 0.0);
  std::size_t differences = 0;
  double seconds = 0;
  for (const ClipEyes& clip : clips) {
    const auto found =
        std::size_t(std::count_if(clip.ratios.begin(), clip.ratios.end(), [](double r) { return std::isfinite(r); }));
    const double fps = clip.fps.value();
    model.frames += found;
    seconds += double(found) / fps;
    model.clips += found > 0 ? 1 : 0;
    model.blinks += clip.blinks.size();
    const std::vector<double> closure = closures_of(clip.ratios);
    for (std::size_t b = 0; b < clip.blinks.size(); ++b) {
      durations.push_back(half_depth_frames(closure, clip.blinks[b]) / fps);
      if (b > 0)
        intervals.emplace_back(double(clip.blinks[b].deepest - clip.blinks[b - 1].deepest) / fps,
                               double(clip.ratios.size()) / fps);
    }
    for (const auto& [closed, open] : clip.closed_and_open) {
      frame.add_difference(closed, open, difference);
      ++differences;
    }
  }
  if (model.blinks < kMinimumBlinks || differences == 0)
    throw Error(fmt::format("blinks need at least {} blinks seen with an open frame beside them; the clips show {}",
                            kMinimumBlinks, model.blinks));
  model.rate_per_minute = 60 * double(model.blinks) / seconds;
  double mean = 0, square = 0;
  for (double d : durations) mean += d, square += d * d;
  mean /= double(durations.size());
  model.duration_mean = mean;
  model.duration_sd = std::sqrt(std::max(0.0, square / double(durations.size()) - mean * mean));
  model.interval_shape = most_likely_interval_shape(intervals, 60 / model.rate_per_minute);
  model.closure = median_closure_profile(clips, model.fps);

  const RgbImage& mean_frame = frame.aam_.mean_frame;
  model.frame_width = mean_frame.width, model.frame_height = mean_frame.height;
  model.x0 = frame.x0_, model.y0 = frame.y0_;
  model.patch = RgbImage(frame.width_, frame.height_);
  model.alpha.resize(frame.mask_.size());
  for (int y = 0; y < frame.height_; ++y)
    for (int x = 0; x < frame.width_; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(frame.width_) + std::size_t(x);
      const std::uint8_t* open = mean_frame.at(frame.x0_ + x, frame.y0_ + y);
      for (int k = 0; k < 3; ++k)
        model.patch.at(x, y)[k] = to_byte(float(open[k] + difference[3 * i + std::size_t(k)] / double(differences)));
      model.alpha[i] = to_byte(255.f * frame.mask_[i]);
    }
  return model;
}

BlinkModel learn_blinks(const std::vector<fs::path>& clips, const AamModel& aam, const fs::path& aam_path,
                        int detect_every) {
  DlibLandmarker landmarker;
  const BlinkPatchFrame frame(aam, aam_path, landmarker);
  std::vector<ClipEyes> eyes(clips.size());
  for_each_with_landmarker(
      clips.size(), "finding blinks", default_shape_predictor_path(), kDefaultDetectSize,
      [&](std::size_t i, DlibLandmarker& worker) { eyes[i] = observe_eyes(clips[i], worker, detect_every); },
      &landmarker);
  for (std::size_t i = 0; i < clips.size(); ++i)
    for (const Blink& b : eyes[i].blinks)
      info("{}: blink at frame {} (frames {} to {}), closure {:.2f}", clips[i].string(), b.deepest, b.start, b.end - 1,
           b.depth);
  return BlinkModel::learn(eyes, frame);
}

void BlinkModel::sample_closure(FrameRate rate, std::uint64_t seed, std::vector<double>& closures) const {
  std::fill(closures.begin(), closures.end(), 0.0);
  const double mean_interval = 60 / rate_per_minute, scale = mean_interval / interval_shape;
  // The profile's own length at half closure, which each blink's drawn duration stretches.
  // (A loaded profile may peak at an end: the half-depth crossings need a frame on either side.)
  const auto peak = std::max_element(closure.begin(), closure.end());
  const std::size_t deepest = std::clamp(std::size_t(peak - closure.begin()), std::size_t(1), closure.size() - 2);
  const double profile_duration = half_depth_frames(closure, {1, deepest, closure.size() - 1, *peak}) / fps.value();
  const double sd = std::max(duration_sd, 1e-3);
  std::mt19937_64 random(seed);
  std::gamma_distribution<double> interval(interval_shape, scale);
  // The interval the animation starts in is length-biased (shape + 1), and it starts at a uniform
  // point of it.
  std::gamma_distribution<double> first_interval(interval_shape + 1, scale);
  std::uniform_real_distribution<double> uniform;
  std::gamma_distribution<double> duration(duration_mean * duration_mean / (sd * sd), sd * sd / duration_mean);
  const double end = double(closures.size()) / rate.value();
  double start = first_interval(random) * uniform(random);
  while (start < end) {
    const double stretch =
        std::clamp(duration(random), 1 / fps.value(), 2 * kMaxBlinkSeconds) / std::max(profile_duration, 1e-6);
    const double span = stretch * double(closure.size() - 1);  // in profile frames scaled
    for (auto f = std::size_t(std::max(0.0, std::ceil(start * rate.value()))); f < closures.size(); ++f) {
      const double u = (double(f) / rate.value() - start) * fps.value() / stretch;
      if (u >= double(closure.size() - 1)) break;
      const auto i = std::size_t(u);
      const double w = u - double(i);
      closures[f] = (1 - w) * closure[i] + w * closure[i + 1];
    }
    start += std::max(interval(random), (span + 1) / fps.value());
  }
}

namespace {

std::string hex_row(const RgbImage& patch, const std::vector<std::uint8_t>& alpha, int y) {
  std::string row;
  row.reserve(std::size_t(patch.width) * 8);
  for (int x = 0; x < patch.width; ++x) {
    const std::uint8_t* p = patch.at(x, y);
    row += fmt::format("{:02x}{:02x}{:02x}{:02x}", p[0], p[1], p[2],
                       alpha[std::size_t(y) * std::size_t(patch.width) + std::size_t(x)]);
  }
  return row;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

const nlohmann::json& member(const nlohmann::json& j, const char* key, const fs::path& path) {
  if (!j.is_object() || !j.contains(key)) throw Error(fmt::format("blinks file without its \"{}\"", key), path);
  return j[key];
}

double number_in(const nlohmann::json& j, const char* key, double low, double high, const fs::path& path) {
  const nlohmann::json& v = member(j, key, path);
  if (!v.is_number() || !(v.get<double>() >= low && v.get<double>() <= high))
    throw Error(fmt::format("\"{}\" must be a number in [{}, {}]", key, low, high), path);
  return v.get<double>();
}

void read_patch(const nlohmann::json& j, BlinkModel& model, const fs::path& path) {
  constexpr double kMaxSide = 16384;
  model.frame_width = int(number_in(j, "frame_width", 2, kMaxSide, path));
  model.frame_height = int(number_in(j, "frame_height", 2, kMaxSide, path));
  model.x0 = int(number_in(j, "x", 0, model.frame_width - 1, path));
  model.y0 = int(number_in(j, "y", 0, model.frame_height - 1, path));
  const int width = int(number_in(j, "width", 2, model.frame_width - model.x0, path));
  const int height = int(number_in(j, "height", 2, model.frame_height - model.y0, path));
  const nlohmann::json& rows = member(j, "rgba", path);
  if (!rows.is_array() || rows.size() != std::size_t(height))
    throw Error(fmt::format("\"rgba\" must hold the patch's {} rows", height), path);
  model.patch = RgbImage(width, height);
  model.alpha.assign(std::size_t(width) * std::size_t(height), 0);
  for (int y = 0; y < height; ++y) {
    const nlohmann::json& row = rows[std::size_t(y)];
    if (!row.is_string() || row.get_ref<const std::string&>().size() != std::size_t(width) * 8)
      throw Error(fmt::format("patch row {} must be {} hexadecimal digits", y, width * 8), path);
    const std::string& digits = row.get_ref<const std::string&>();
    for (int x = 0; x < width; ++x)
      for (int k = 0; k < 4; ++k) {
        const int high = hex_digit(digits[std::size_t(8 * x + 2 * k)]);
        const int low = hex_digit(digits[std::size_t(8 * x + 2 * k + 1)]);
        if (high < 0 || low < 0) throw Error(fmt::format("patch row {} is not hexadecimal", y), path);
        const auto byte = std::uint8_t(16 * high + low);
        if (k < 3)
          model.patch.at(x, y)[k] = byte;
        else
          model.alpha[std::size_t(y) * std::size_t(width) + std::size_t(x)] = byte;
      }
  }
}

}  // namespace

void BlinkModel::save(const fs::path& path) const {
  nlohmann::json rows = nlohmann::json::array();
  for (int y = 0; y < patch.height; ++y) rows.push_back(hex_row(patch, alpha, y));
  const nlohmann::json j{
      {"format", "lipmotion-blinks"},
      {"version", kVersion},
      {"fps", fps.to_string()},
      {"clips", clips},
      {"frames", frames},
      {"blinks", blinks},
      {"rate_per_minute", rate_per_minute},
      {"interval", {{"distribution", "gamma"}, {"mean_seconds", 60 / rate_per_minute}, {"shape", interval_shape}}},
      {"duration_seconds", {{"mean", duration_mean}, {"sd", duration_sd}}},
      {"closure", closure},
      {"patch",
       {{"frame_width", frame_width},
        {"frame_height", frame_height},
        {"x", x0},
        {"y", y0},
        {"width", patch.width},
        {"height", patch.height},
        {"rgba", rows}}}};
  write_text_atomically(path, j.dump(1) + "\n");
}

BlinkModel BlinkModel::load(const fs::path& path) {
  nlohmann::json j = read_json_document(path, "lipmotion-blinks", "blinks", kVersion);
  BlinkModel model;
  const nlohmann::json& fps = member(j, "fps", path);
  try {
    model.fps = FrameRate::parse(fps.is_string() ? fps.get<std::string>() : std::string());
  } catch (const std::exception& e) {
    throw Error(std::string("bad \"fps\": ") + e.what(), path);
  }
  if (model.fps.value() <= 0 || model.fps.value() > 1000) throw Error("\"fps\" must be in (0, 1000]", path);
  // Beyond two blinks a second the eyes would be closed more than open.
  model.rate_per_minute = number_in(j, "rate_per_minute", 0.1, 120, path);
  model.interval_shape = number_in(member(j, "interval", path), "shape", kMinShape, kMaxShape, path);
  const nlohmann::json& duration = member(j, "duration_seconds", path);
  model.duration_mean = number_in(duration, "mean", 1e-3, kMaxBlinkSeconds * 2, path);
  model.duration_sd = number_in(duration, "sd", 0, kMaxBlinkSeconds * 2, path);
  const nlohmann::json& closure = member(j, "closure", path);
  constexpr std::size_t kMaxProfile = 1000;
  if (!closure.is_array() || closure.size() < 3 || closure.size() > kMaxProfile)
    throw Error("\"closure\" must list 3 to 1000 closures", path);
  for (const nlohmann::json& c : closure) {
    if (!c.is_number() || !(c.get<double>() >= 0 && c.get<double>() <= 1))
      throw Error("\"closure\" values must be numbers in [0, 1]", path);
    model.closure.push_back(c.get<double>());
  }
  if (*std::max_element(model.closure.begin(), model.closure.end()) <= 0)
    throw Error("\"closure\" never closes the eyes", path);
  for (const auto& [key, count] :
       {std::pair{"clips", &model.clips}, std::pair{"frames", &model.frames}, std::pair{"blinks", &model.blinks}})
    if (j.contains(key)) {
      if (!j[key].is_number_unsigned()) throw Error(fmt::format("\"{}\" must be a count", key), path);
      *count = j[key].get<std::size_t>();
    }
  read_patch(member(j, "patch", path), model, path);
  return model;
}

void draw_blink(const BlinkModel& model, double closure, const Similarity& mean_to_target, RgbImage& target) {
  if (closure <= 0 || target.empty()) return;
  const double w = model.patch.width, h = model.patch.height;
  double left = 1e300, right = -1e300, top = 1e300, bottom = -1e300;
  for (const auto& [cx, cy] :
       {std::pair{0.0, 0.0}, std::pair{w - 1, 0.0}, std::pair{0.0, h - 1}, std::pair{w - 1, h - 1}}) {
    const Eigen::Vector2d p = mean_to_target.apply(Eigen::Vector2d(model.x0 + cx, model.y0 + cy));
    left = std::min(left, p.x()), right = std::max(right, p.x()), top = std::min(top, p.y()),
    bottom = std::max(bottom, p.y());
  }
  const int x0 = std::max(0, int(std::floor(left))), x1 = std::min(target.width - 1, int(std::ceil(right)));
  const int y0 = std::max(0, int(std::floor(top))), y1 = std::min(target.height - 1, int(std::ceil(bottom)));
  const Similarity back = mean_to_target.inverse();
  const ImageView patch = model.patch.view();
  const float weight = float(std::min(closure, 1.0)) / 255.f;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector2d at = back.apply(Eigen::Vector2d(x, y));
      const double px = at.x() - model.x0, py = at.y() - model.y0;
      if (px < 0 || py < 0 || px > w - 1 || py > h - 1) continue;
      const int ix = std::min(int(px), model.patch.width - 2), iy = std::min(int(py), model.patch.height - 2);
      const float fx = float(px - ix), fy = float(py - iy);
      const std::uint8_t* a = model.alpha.data() + std::size_t(iy) * std::size_t(model.patch.width) + std::size_t(ix);
      const float alpha = (1 - fy) * ((1 - fx) * a[0] + fx * a[1]) +
                          fy * ((1 - fx) * a[model.patch.width] + fx * a[model.patch.width + 1]);
      if (alpha <= 0) continue;
      float rgb[3];
      sample_bilinear(patch, float(px), float(py), rgb);
      const float k = alpha * weight;
      std::uint8_t* out = target.at(x, y);
      for (int c = 0; c < 3; ++c) out[c] = to_byte((1 - k) * float(out[c]) + k * rgb[c]);
    }
}

fs::path blinks_path_for(const fs::path& face_model) { return face_model.parent_path() / "blinks.json"; }

}  // namespace lipmotion::face
