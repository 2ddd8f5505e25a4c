// Natural blinks learnt from a speaker's own video, for animations drawn without a background
// video (whose eyes would otherwise never close: the 23-point face model has no eyelid points).
//
// Each frame's eye aspect ratio (Soukupová & Čech 2016) comes from dlib's 68 points; a blink is a
// short dip of it (detect_blinks). From the dips: the blink rate, a gamma distribution of the
// intervals between blinks, the blink's duration and its mean closure profile; and the closed
// eyes' appearance in the face model's mean frame: each blink's closed frame minus an open frame
// of the same clip, both mapped into the mean frame through the similarity of their stable points
// (nose, eye corners) onto the mean frame's, averaged and added to the mean frame's eyes under a
// feathered mask. The difference keeps the mean frame's own lighting; only the lids change.
//
// The file is JSON (docs/FACE_MODEL.md, "Blinks"; docs/FORMATS.md): {"format":
// "lipmotion-blinks", "version": 1, …}, the patch embedded as hexadecimal RGBA rows.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "core/frame_rate.hpp"
#include "face/aam_model.hpp"
#include "face/dlib_landmarks.hpp"
#include "face/image.hpp"
#include "face/landmarks.hpp"
#include "face/procrustes.hpp"

namespace lipmotion::face {

// The mean of the two eyes' (|p2 − p6| + |p3 − p5|) / (2 |p1 − p4|) over dlib's 68 points.
double eye_aspect_ratio(const Points& ibug68);

// One dip of the eye aspect ratio: frames [start, end), the most closed at `deepest`, `depth`
// its closure there (1 − ratio / the clip's open ratio).
struct Blink {
  std::size_t start = 0, deepest = 0, end = 0;
  double depth = 0;
};

// The rule: the clip's open ratio is the median of its ratios; a frame's closure is 1 − ratio /
// open. A blink is a run of frames of closure at least kBlinkClosure, no longer than
// kMaxBlinkSeconds, whose deepest frame reaches kBlinkDepth, widened to the frames on either side
// still closed by kBlinkEdgeClosure; runs touching a lost frame (NaN) or the clip's ends are not
// counted (they may be longer than they look).
inline constexpr double kBlinkClosure = 0.2;
inline constexpr double kBlinkDepth = 0.3;
inline constexpr double kBlinkEdgeClosure = 0.1;
inline constexpr double kMaxBlinkSeconds = 0.5;
std::vector<Blink> detect_blinks(std::span<const double> ratios, FrameRate fps);

// A frame of a clip kept for its eyes: the pixels around them (the box of the frame at (x0, y0),
// kCropMargin eye widths beyond the eyes' points on every side, within the frame) and dlib's 68
// points in the frame's coordinates. What the closed-eye patch needs of the frame, whatever the
// face model: a clip's eyes are observed once and learnt from for any face model.
struct EyeFrame {
  std::size_t index = 0;  // in the clip
  int x0 = 0, y0 = 0;
  RgbImage pixels;
  Points points;
};
inline constexpr double kCropMargin = 1.0;

// What one clip shows: its own frame rate, its ratios, the blinks in them, and for each blink with
// an open frame near it (closure below kBlinkEdgeClosure within 10 frames) its deepest frame and
// that open one.
struct ClipEyes {
  FrameRate fps;
  std::vector<double> ratios;  // NaN where no face was found
  std::vector<Blink> blinks;
  std::vector<std::pair<EyeFrame, EyeFrame>> closed_and_open;
};

// What observe_eyes makes of a clip; raised whenever that changes, so that caches of its results
// (the speaker build's) are made again.
inline constexpr int kEyesAlgorithmVersion = 1;

// How often dlib's face detector runs while the eyes are read (`aam blinks --detect-every`, and
// `speaker build`): the landmarks follow the face in between.
inline constexpr int kDefaultEyesDetectEvery = 10;

// A clip's eyes: dlib on every frame (the detector every `detect_every`), at the frame rate the
// media declares; then the blinks' frames decoded again and cropped.
ClipEyes observe_eyes(const std::filesystem::path& video, DlibLandmarker& landmarker, int detect_every);

class BlinkModel;

// The mean frame's eyes: their dlib points, the patch box around them and its feathered mask.
class BlinkPatchFrame {
 public:
  // Error naming the face model when dlib finds no face in its mean frame.
  BlinkPatchFrame(const AamModel& aam, const std::filesystem::path& aam_path, DlibLandmarker& landmarker);

 private:
  friend class BlinkModel;
  // The closed frame minus the open one over the patch box, both mapped into the mean frame,
  // added to `sum` (RGB, row-major).
  void add_difference(const EyeFrame& closed, const EyeFrame& open, std::vector<double>& sum) const;
  const AamModel& aam_;
  Points stable_points_;  // the mean frame's nose and eye corners
  int x0_ = 0, y0_ = 0, width_ = 0, height_ = 0;
  std::vector<float> mask_;
};

class BlinkModel {
 public:
  static constexpr int kVersion = 1;
  static constexpr std::size_t kMinimumBlinks = 5;

  FrameRate fps;
  double rate_per_minute = 0;
  double interval_shape = 1;                  // of the gamma distribution of intervals, whose mean is 60 / rate
  double duration_mean = 0, duration_sd = 0;  // seconds, at half the blink's depth
  std::vector<double> closure;                // the median profile at fps, its peak 1, starting and ending open
  std::size_t clips = 0, frames = 0, blinks = 0;
  int frame_width = 0, frame_height = 0;  // of the mean frame it was learnt for
  int x0 = 0, y0 = 0;                     // the patch's box in the mean frame
  RgbImage patch;                         // the closed eyes
  std::vector<std::uint8_t> alpha;        // the feathered mask, 0 to 255, one per patch pixel

  // Error when the clips hold fewer than kMinimumBlinks blinks. Clips of another frame rate than
  // most clips' (which the model takes) count for the rate, intervals, durations and look, not for
  // the closure profile.
  static BlinkModel learn(const std::vector<ClipEyes>& clips, const BlinkPatchFrame& frame);

  // Each output frame's closure at `rate`, 0 open to 1 closed (as many as `closures` holds):
  // blinks at seeded times drawn from the interval distribution (the first from its stationary
  // forward recurrence), each the closure profile stretched to a duration drawn from a gamma
  // distribution of the learnt mean and sd, never overlapping.
  void sample_closure(FrameRate rate, std::uint64_t seed, std::vector<double>& closures) const;

  void save(const std::filesystem::path& path) const;         // atomically
  static BlinkModel load(const std::filesystem::path& path);  // Error naming the file
};

// `aam blinks`: the blinks of a speaker's clips (dlib on every core, the detector every
// `detect_every` frames), each found blink told at --verbose, learnt for the face model `aam`
// (read from `aam_path`, named in errors). Errors as BlinkPatchFrame and BlinkModel::learn.
BlinkModel learn_blinks(const std::vector<std::filesystem::path>& clips, const AamModel& aam,
                        const std::filesystem::path& aam_path, int detect_every);

// The closed eyes blended into `target` by `closure` (0: untouched), the mean frame's pixels
// mapped to the target's by `mean_to_target`. Allocation-free.
void draw_blink(const BlinkModel& model, double closure, const Similarity& mean_to_target, RgbImage& target);

// Where a speaker's blinks are kept: beside its face model.
std::filesystem::path blinks_path_for(const std::filesystem::path& face_model);

}  // namespace lipmotion::face
