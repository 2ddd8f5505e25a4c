#include "export/animation.hpp"

#include <cmath>

#include "core/error.hpp"

namespace lipmotion::exports {
namespace {

// The start of frame `k` in whole centiseconds, rounded down (exact arithmetic on the rational rate).
std::int64_t frame_start_cs(std::size_t k, FrameRate fps) {
  return static_cast<std::int64_t>(k) * 100 * fps.den / fps.num;
}

}  // namespace

std::vector<MouthCue> cues_of(std::span<const MouthShape> shapes, FrameRate fps, std::int64_t duration) {
  std::vector<MouthCue> cues;
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const std::int64_t start = frame_start_cs(k, fps);
    if (start >= duration) break;
    const std::int64_t end = std::min(frame_start_cs(k + 1, fps), duration);
    if (end <= start) continue;
    if (!cues.empty() && cues.back().shape == shapes[k])
      cues.back().end = end;
    else
      cues.push_back({start, end, shapes[k]});
  }
  if (!cues.empty()) {
    cues.front().start = 0;
    cues.back().end = duration;
  }
  return cues;
}

Animation make_animation(std::span<const MouthFrame> frames, FrameRate fps, double duration_seconds,
                         std::string sound_file, const MouthCalibration& calibration, const ShapeSet& shape_set) {
  if (!std::isfinite(duration_seconds) || duration_seconds < 0) throw Error("the sound's length is not a duration");
  Animation a;
  a.fps = fps;
  a.duration = static_cast<std::int64_t>(std::floor(duration_seconds * 100.0 + 1e-6));
  a.sound_file = std::move(sound_file);
  a.shape_set = shape_set;
  a.cues = cues_of(choose_shapes(frames, calibration, shape_set), fps, a.duration);
  a.visemes.reserve(frames.size());
  a.blendshapes.reserve(frames.size());
  for (const MouthFrame& frame : frames) {
    a.visemes.push_back(viseme_weights(frame, calibration));
    a.blendshapes.push_back(blendshape_weights(frame, calibration));
  }
  return a;
}

}  // namespace lipmotion::exports
