// `aam evaluate`: how well the face model tracks held-out videos, against dlib's own 68-point
// predictions run on every frame (detector included): landmark error in percent of the outer
// eye-corner distance, frame-to-frame jitter, speed, and the PSNR of the lower face rendered
// from the track over the original frames.
//
// Lower face: the pixels the rendered mesh covers below the line halfway between the outer eye
// corners and the top of the upper lip (iBUG 51): from about the middle of the nose to the chin,
// across the face. Jitter: the mean length of the second difference of each point's position
// over three consecutive frames (a steady motion has none), in percent of the eye distance.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "face/tracker.hpp"

namespace lipmotion::face {

struct EvaluateRequest {
  std::vector<std::filesystem::path> videos;
  std::filesystem::path model;
  std::filesystem::path output;  // optional JSON report
  TrackOptions tracking;
};

struct ClipEvaluation {
  std::string clip;
  std::size_t frames = 0;
  std::size_t compared = 0;  // frames where both the model and dlib found the face
  std::size_t aam_lost = 0;
  double landmark_error = 0;                 // % of eye distance, mean over compared frames and points
  double aam_jitter = 0, dlib_jitter = 0;    // % of eye distance
  double psnr = 0;                           // lower face, dB
  double aam_seconds = 0, dlib_seconds = 0;  // wall time, each including decoding
  double squared_error = 0, pixels = 0;      // pooled for the overall PSNR
};

struct Evaluation {
  std::vector<ClipEvaluation> clips;
  ClipEvaluation overall;
  std::string table() const;
};

Evaluation evaluate_face_model(const EvaluateRequest& request);

// Lower-face PSNR (see above) of `rendered` against `original`, accumulating into `squared_error`
// and `pixels` (channel values); `points` are the model's points where the face was drawn.
void accumulate_lower_face_error(const AamModel& model, const Points& points, const ImageView& original,
                                 const ImageView& rendered, double& squared_error, double& pixels);
double psnr_of(double squared_error, double pixels);

}  // namespace lipmotion::face
