// Small head motion learnt from a speaker's tracked poses, for animations drawn without a
// background video (which would otherwise show a frozen head). Each frame's pose (x' = s R x + t,
// from `aam track`'s pose sidecar) is taken relative to its clip's mean pose as four components
// in the face's own units: log scale, rotation (radians), and the translation divided by the
// clip's mean scale (normalised-frame units, so the motion fits any image size). Each component
// is an independent second-order autoregressive process fitted by least squares over the runs of
// found frames; sampling it gives a stationary, seed-determined motion.
//
// The file is JSON (docs/FACE_MODEL.md, "Head motion"): {"format": "lipmotion-head-motion",
// "version": 1, "fps": "25", "clips": N, "frames": M, "components": [{"name", "ar": [a1, a2],
// "innovation_sd", "sd"} x4]}.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"
#include "face/image.hpp"
#include "face/procrustes.hpp"
#include "face/tracker.hpp"

namespace lipmotion::face {

// A pose relative to a reference pose, in the components above.
struct HeadOffset {
  double log_scale = 0, rotation = 0, dx = 0, dy = 0;
  // The reference pose moved by this offset.
  Similarity applied_to(const Similarity& reference) const;
};

class HeadMotionModel {
 public:
  static constexpr int kVersion = 1;
  static constexpr int kComponents = 4;
  struct Component {
    double a1 = 0, a2 = 0;     // x_t = a1 x_{t-1} + a2 x_{t-2} + e_t
    double innovation_sd = 0;  // of e_t
    double stationary_sd() const;
  };
  static const std::array<std::string, kComponents>& component_names();

  FrameRate fps;
  std::array<Component, kComponents> components;
  std::size_t clips = 0, frames = 0;  // what it was learnt from

  // Error when the poses hold fewer than kMinimumFrames usable frames (in runs of at least
  // three found frames), or a component's fitted process is not stationary.
  static constexpr std::size_t kMinimumFrames = 50;
  static HeadMotionModel learn(const std::vector<std::vector<FramePose>>& clips, FrameRate fps);

  // `count` offsets at `rate` (interpolated from the model's own rate), the same for the same seed.
  std::vector<HeadOffset> sample(std::size_t count, FrameRate rate, std::uint64_t seed) const;

  void save(const std::filesystem::path& path) const;              // atomically
  static HeadMotionModel load(const std::filesystem::path& path);  // Error naming the file
};

// `target` (resized to `source`'s size) showing `source` moved by `motion` (image pixels to image
// pixels); where the motion uncovers the frame's edge, the edge pixels repeat.
void move_image(const ImageView& source, const Similarity& motion, RgbImage& target);

// Where a speaker's head motion is kept: beside its face model.
std::filesystem::path head_motion_path_for(const std::filesystem::path& face_model);

}  // namespace lipmotion::face
