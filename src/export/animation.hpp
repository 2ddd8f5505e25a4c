// What the exports are written from: one clip's frames as mouth shapes, visemes and
// blendshapes, with the clip's timing. Made once from the face's parameters; each exporter
// (exporters.hpp) writes a part of it in its format.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"
#include "export/mouth_mapping.hpp"

namespace lipmotion::exports {

// Rhubarb works in centiseconds: a cue's times are whole hundredths of a second.
struct MouthCue {
  std::int64_t start = 0, end = 0;  // centiseconds
  MouthShape shape = MouthShape::X;
};

struct Animation {
  FrameRate fps;
  std::int64_t duration = 0;  // the sound's length, in centiseconds (truncated, as Rhubarb does)
  std::string sound_file;     // absolute path of the sound, or empty when there is none
  ShapeSet shape_set;
  std::vector<MouthCue> cues;                  // in order, each ending where the next starts
  std::vector<VisemeWeights> visemes;          // per frame
  std::vector<BlendshapeWeights> blendshapes;  // per frame
};

// Per-frame shapes as cues: frame k spans [k/fps, (k+1)/fps) truncated to centiseconds, equal
// neighbours joined, the first starting at 0 and the last ending at `duration` (frames past it
// dropped, the last frame's shape held to it when the frames end earlier).
std::vector<MouthCue> cues_of(std::span<const MouthShape> shapes, FrameRate fps, std::int64_t duration);

// The animation of `frames` (their phones and mouths) for a sound of `duration_seconds`.
Animation make_animation(std::span<const MouthFrame> frames, FrameRate fps, double duration_seconds,
                         std::string sound_file, const MouthCalibration& calibration, const ShapeSet& shape_set);

}  // namespace lipmotion::exports
