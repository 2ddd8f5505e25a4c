// `aam render`: combined parameters back to shape and texture, drawn over a background frame
// (the matching frame of a video, or the model's own mean frame) and encoded as H.264 with the
// sound of an audio file.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/limits.hpp"
#include "face/aam_model.hpp"
#include "face/tracker.hpp"
#include "media/video_writer.hpp"
#include "track/track.hpp"

namespace lipmotion::face {

// The hot path: one face drawn into an image, without allocating.
//
// The texture's rim along the jaw and cheeks is learnt from pixels where the tracked outline
// met the recordings' backdrop, so it carries the backdrop's colour: drawn over a target whose
// own face lies there, it would show as a sliver of backdrop. Each rim pixel (kRimFraction of the
// reference frame's width) is drawn between the texture just inside it and the modelled rim, at
// the point of that line nearest what the target shows under it: the modelled contour where the
// target has backdrop, the face's own colour where it has skin. Outside the outline the face fades into the
// target over a feathered band (kFeatherPixels), so no hard edge shows where the drawn jaw and the
// target's own differ. No pixel inside the outline is copied from the target.
class FaceRenderer {
 public:
  static constexpr double kRimFraction = 0.04;
  static constexpr double kFeatherPixels = 3.0;

  // `blend_edge` false: the model's texture as it is, rim and all, with a hard edge (what the
  // fitter expects to see).
  explicit FaceRenderer(const AamModel& model, bool blend_edge = true);
  void draw(const Eigen::VectorXd& combined, const Similarity& pose, double gain, double bias, RgbImage& target);
  // The mesh's points in the image for the last face drawn.
  const Points& last_points() const { return points_; }
  // The mesh's outer boundary as a closed loop of point indices (its polygon is the face outline).
  const std::vector<int>& outline() const { return outline_; }

 private:
  struct Box {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive
  };
  Box box_around_outline(const RgbImage& target) const;
  void draw_rim_nearest_target(const Box& box, RgbImage& target);
  void feather(const Box& box, RgbImage& target) const;

  const AamModel& model_;
  TextureVector texture_;
  Points points_;
  PiecewiseAffineWarp::DrawBuffer buffer_;
  bool blend_edge_;
  std::vector<int> outline_;
  std::vector<std::pair<int, int>> rim_sources_;   // (rim texture pixel, the pixel inside it that it copies)
  std::vector<std::uint8_t> under_, as_modelled_;  // the box's pixels before drawing, and as modelled
};

// Whether (x, y) lies inside the polygon through `points` in the order of `loop` (even-odd rule).
bool inside_outline(const Points& points, const std::vector<int>& loop, double x, double y);

struct RenderRequest {
  std::filesystem::path track, model, output;
  std::filesystem::path background;  // optional video to draw on
  std::filesystem::path audio;       // optional media whose sound to mux
  std::filesystem::path pose;        // optional pose sidecar (from `aam track`)
  media::VideoWriterOptions video;
  TrackOptions background_fit;                       // to find the face in the background when no pose is given
  double max_duration = kDefaultMaxDurationSeconds;  // longest track rendered: a bound on the video's size
};

struct RenderReport {
  std::size_t frames = 0;
  std::string pose_source;  // where the faces' positions came from
};

// Pose: from `pose` when given; else, with a background, from fitting the model to it; else the
// model's mean frame pose (and its typical lighting).
RenderReport render_to_file(const RenderRequest& request);

}  // namespace lipmotion::face
