#include "face/evaluate.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "face/annotate.hpp"
#include "face/render.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Mean second-difference length over runs of consecutive frames that all have points.
double jitter(const std::vector<std::optional<Points>>& frames, const std::vector<double>& eye_distance) {
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t t = 1; t + 1 < frames.size(); ++t) {
    if (!frames[t - 1] || !frames[t] || !frames[t + 1] || eye_distance[t] <= 0) continue;
    const Points second = *frames[t + 1] - 2 * *frames[t] + *frames[t - 1];
    sum += second.rowwise().norm().mean() / eye_distance[t];
    ++count;
  }
  return count ? 100 * sum / double(count) : 0;
}

}  // namespace

double psnr_of(double squared_error, double pixels) {
  if (pixels <= 0) return 0;
  const double mse = squared_error / pixels;
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

void accumulate_lower_face_error(const AamModel& model, const Points& points, const ImageView& original,
                                 const ImageView& rendered, double& squared_error, double& pixels) {
  // The mesh's footprint: the warp drawing a white texture into a black image.
  RgbImage mask(original.width, original.height, 0);
  const TextureVector white = TextureVector::Constant(model.texture_size(), 255.f);
  PiecewiseAffineWarp::DrawBuffer buffer;
  model.warp().draw(white.data(), points, mask, buffer);
  const auto [left_eye, right_eye] = outer_eye_corners(model.scheme);
  const int upper_lip = model.scheme == PointScheme::paper23 ? 6 : 51;
  const double eye_y = (points(left_eye, 1) + points(right_eye, 1)) / 2;
  const double from_y = (eye_y + points(upper_lip, 1)) / 2;
  for (int y = std::max(0, int(std::ceil(from_y))); y < original.height; ++y)
    for (int x = 0; x < original.width; ++x) {
      if (mask.at(x, y)[0] == 0) continue;
      const std::uint8_t* a = original.at(x, y);
      const std::uint8_t* b = rendered.at(x, y);
      for (int c = 0; c < 3; ++c) {
        const double d = double(a[c]) - double(b[c]);
        squared_error += d * d;
      }
      pixels += 3;
    }
}

namespace {

// The tracked landmarks against dlib's on the same frames: the clip's landmark error and both
// jitters, as percentages of the eye distance.
void compare_landmarks(const FaceTrack& tracked, const std::vector<std::optional<Points>>& dlib68, PointScheme scheme,
                       ClipEvaluation& clip) {
  const std::size_t n = std::min(dlib68.size(), tracked.landmarks.frames.size());
  std::vector<std::optional<Points>> dlib(n), aam(n);
  std::vector<double> eye_distance(n, 0);
  const auto [left_eye, right_eye] = outer_eye_corners(scheme);
  double error = 0;
  for (std::size_t f = 0; f < n; ++f) {
    if (dlib68[f]) {
      dlib[f] = select_scheme_points(*dlib68[f], scheme);
      eye_distance[f] = (dlib[f]->row(left_eye) - dlib[f]->row(right_eye)).norm();
    }
    aam[f] = tracked.landmarks.frames[f];
    if (dlib[f] && aam[f] && eye_distance[f] > 0) {
      error += (*aam[f] - *dlib[f]).rowwise().norm().mean() / eye_distance[f];
      ++clip.compared;
    }
  }
  clip.landmark_error = clip.compared ? 100 * error / double(clip.compared) : 0;
  clip.aam_jitter = jitter(aam, eye_distance);
  clip.dlib_jitter = jitter(dlib, eye_distance);
}

// The track rendered over its own frames, against those frames: the clip's lower-face error.
void compare_rendering(const fs::path& video, const FaceTrack& tracked, const AamModel& model, ClipEvaluation& clip) {
  media::VideoDecoder decoder(video);
  media::VideoFrame frame;
  FaceRenderer renderer(model);
  RgbImage rendered;
  while (decoder.next_frame(frame) && std::size_t(frame.index) < tracked.poses.size()) {
    const FramePose& pose = tracked.poses[std::size_t(frame.index)];
    if (!pose.found) continue;
    rendered = RgbImage::copy_of(view_of(frame));
    renderer.draw(tracked.track.features.row(frame.index).transpose(), pose.pose, pose.gain, pose.bias, rendered);
    accumulate_lower_face_error(model, renderer.last_points(), view_of(frame), rendered.view(), clip.squared_error,
                                clip.pixels);
  }
  clip.psnr = psnr_of(clip.squared_error, clip.pixels);
}

// Sums over the clips, each figure weighted as its clip's share of frames (or compared frames).
struct OverallSums {
  double error = 0, aam_jitter = 0, dlib_jitter = 0;
};

void add_to_overall(const ClipEvaluation& clip, ClipEvaluation& all, OverallSums& sums) {
  all.frames += clip.frames;
  all.compared += clip.compared;
  all.aam_lost += clip.aam_lost;
  all.aam_seconds += clip.aam_seconds;
  all.dlib_seconds += clip.dlib_seconds;
  all.squared_error += clip.squared_error;
  all.pixels += clip.pixels;
  sums.error += clip.landmark_error * double(clip.compared);
  sums.aam_jitter += clip.aam_jitter * double(clip.frames);
  sums.dlib_jitter += clip.dlib_jitter * double(clip.frames);
}

void finish_overall(const OverallSums& sums, ClipEvaluation& all) {
  all.clip = "all";
  all.landmark_error = all.compared ? sums.error / double(all.compared) : 0;
  all.aam_jitter = all.frames ? sums.aam_jitter / double(all.frames) : 0;
  all.dlib_jitter = all.frames ? sums.dlib_jitter / double(all.frames) : 0;
  all.psnr = psnr_of(all.squared_error, all.pixels);
}

void write_report(const Evaluation& evaluation, const fs::path& model, const fs::path& output) {
  nlohmann::json report = nlohmann::json::array();
  auto entry = [](const ClipEvaluation& c) {
    return nlohmann::json{{"clip", c.clip},
                          {"frames", c.frames},
                          {"compared_frames", c.compared},
                          {"lost_frames", c.aam_lost},
                          {"landmark_error_percent", c.landmark_error},
                          {"aam_jitter_percent", c.aam_jitter},
                          {"dlib_jitter_percent", c.dlib_jitter},
                          {"lower_face_psnr_db", c.psnr},
                          {"aam_frames_per_second", c.aam_seconds > 0 ? double(c.frames) / c.aam_seconds : 0},
                          {"dlib_frames_per_second", c.dlib_seconds > 0 ? double(c.frames) / c.dlib_seconds : 0}};
  };
  for (const auto& c : evaluation.clips) report.push_back(entry(c));
  const nlohmann::json document{{"model", model.string()}, {"overall", entry(evaluation.overall)}, {"clips", report}};
  write_text_atomically(output, document.dump(2) + "\n");
}

}  // namespace

Evaluation evaluate_face_model(const EvaluateRequest& request) {
  if (request.videos.empty()) throw UsageError("no videos to evaluate");
  if (!request.output.empty()) {
    std::vector<fs::path> inputs = request.videos;
    inputs.push_back(request.model);
    ensure_not_an_input(request.output, inputs);
  }
  const AamModel model = AamModel::load(request.model);
  DlibLandmarker landmarker(request.tracking.predictor, request.tracking.detect_size);
  FaceTracker tracker(model, request.tracking);
  Evaluation evaluation;
  OverallSums sums;
  for (const fs::path& video : request.videos) {
    ClipEvaluation clip;
    clip.clip = video.stem().string();
    auto start = std::chrono::steady_clock::now();
    const FaceTrack tracked = tracker.track(video);
    clip.aam_seconds = seconds_since(start);
    start = std::chrono::steady_clock::now();
    const std::vector<std::optional<Points>> dlib68 = dlib_landmarks_of_video(video, landmarker, 1);
    clip.dlib_seconds = seconds_since(start);
    clip.frames = tracked.poses.size();
    clip.aam_lost = tracked.lost_frames;
    compare_landmarks(tracked, dlib68, model.scheme, clip);
    compare_rendering(video, tracked, model, clip);
    add_to_overall(clip, evaluation.overall, sums);
    evaluation.clips.push_back(clip);
  }
  finish_overall(sums, evaluation.overall);
  if (!request.output.empty()) write_report(evaluation, request.model, request.output);
  return evaluation;
}

std::string Evaluation::table() const {
  std::string out = fmt::format("{:<10} {:>6} {:>6} {:>10} {:>9} {:>9} {:>9} {:>8} {:>8}\n", "clip", "frames", "lost",
                                "error %", "aam jit%", "dlib jit%", "PSNR dB", "aam fps", "dlib fps");
  const auto row = [&](const ClipEvaluation& c) {
    out += fmt::format("{:<10} {:>6} {:>6} {:>10.2f} {:>9.3f} {:>9.3f} {:>9.2f} {:>8.1f} {:>8.1f}\n", c.clip, c.frames,
                       c.aam_lost, c.landmark_error, c.aam_jitter, c.dlib_jitter, c.psnr,
                       c.aam_seconds > 0 ? double(c.frames) / c.aam_seconds : 0,
                       c.dlib_seconds > 0 ? double(c.frames) / c.dlib_seconds : 0);
  };
  for (const auto& c : clips) row(c);
  row(overall);
  return out;
}

}  // namespace lipmotion::face
