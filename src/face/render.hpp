// `aam render`: combined parameters back to shape and texture, drawn over a background frame
// (the matching frame of a video, or the model's own mean frame) and encoded as H.264 with the
// sound of an audio file.
#pragma once

#include <filesystem>
#include <string>

#include "face/aam_model.hpp"
#include "face/tracker.hpp"
#include "media/video_writer.hpp"
#include "phonetics/track.hpp"

namespace lipmotion::face {

// The hot path: one face drawn into an image, without allocating.
class FaceRenderer {
 public:
  explicit FaceRenderer(const AamModel& model);
  void draw(const Eigen::VectorXd& combined, const Similarity& pose, double gain, double bias, RgbImage& target);
  // The mesh's points in the image for the last face drawn.
  const Points& last_points() const { return points_; }

 private:
  const AamModel& model_;
  TextureVector texture_;
  Points points_;
  PiecewiseAffineWarp::DrawBuffer buffer_;
};

struct RenderRequest {
  std::filesystem::path track, model, output;
  std::filesystem::path background;  // optional video to draw on
  std::filesystem::path audio;       // optional media whose sound to mux
  std::filesystem::path pose;        // optional pose sidecar (from `aam track`)
  VideoWriterOptions video;
  TrackOptions background_fit;       // to find the face in the background when no pose is given
};

struct RenderReport {
  std::size_t frames = 0;
  std::string pose_source;  // where the faces' positions came from
};

// Pose: from `pose` when given; else, with a background, from fitting the model to it; else the
// model's mean frame pose (and its typical lighting).
RenderReport render_to_file(const RenderRequest& request);

}  // namespace lipmotion::face
