// `aam track`: the AAM fitted to every frame of a video. dlib's detector and predictor start the
// fit on the first frame; each later frame starts from the previous fit. A fit whose texture the
// model cannot explain (residual above a threshold) has lost the face: dlib re-detects, and
// frames where no face is found are marked as lost and hold the last good parameters. A video
// with no face at all gives a track whose every frame is lost (face_found() is false): callers
// that go through many recordings skip it; track_video() and track_to_files() report it as an error.
//
// Faces larger than the model (720p and 1080p video) are fitted in a FaceWindow around the
// previous frame's face, scaled down to the model's size.
//
// Besides the track (docs/FORMATS.md, "Tracks": y0..y{d-1} are the combined parameters), each frame's pose and
// lighting go to a sidecar file X.pose.csv beside X.track.csv, so that `aam render` can put the
// face back where it was: `frame,t,found,scale,rotation,tx,ty,gain,bias,residual` where the pose
// maps the model's normalised frame to image pixels (x' = s R x + t).
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "core/frame_rate.hpp"
#include "face/aam_fit.hpp"
#include "face/dlib_landmarks.hpp"
#include "face/face_window.hpp"
#include "face/landmarks.hpp"
#include "phonetics/alignment.hpp"
#include "track/track.hpp"

namespace lipmotion::face {

struct TrackOptions {
  AamFitOptions fit;
  double lost_residual = 0.25;  // RMS unexplained normalised texture beyond which the face is lost
  std::filesystem::path predictor = default_shape_predictor_path();
  int detect_size = kDefaultDetectSize;  // longer side of the frames dlib's detector sees
  void validate() const;
};

struct FramePose {
  bool found = false;
  Similarity pose;
  double gain = 1, bias = 0;
  double residual = 0;
};

struct FaceTrack {
  track::Track track;
  LandmarkTrack landmarks;  // the model's points per frame (none where lost)
  std::vector<FramePose> poses;
  std::size_t lost_frames = 0;
  std::size_t detections = 0;  // times dlib was run to (re)start the fit
  bool face_found() const { return lost_frames < poses.size(); }
};

// Holds what is costly to set up (dlib's models, the fitter's precomputed update), for tracking
// many videos.
class FaceTracker {
 public:
  FaceTracker(const AamModel& model, const TrackOptions& options);
  FaceTrack track(const std::filesystem::path& video, const phonetics::Alignment* alignment = nullptr);

 private:
  // The fit started from (shape_params, pose) in the window around `around` (image pixels), its
  // pose in the image's pixels.
  AamFit fit_in_window(const ImageView& image, const Points& around, const Eigen::VectorXd& shape_params,
                       const Similarity& pose);
  const AamModel& model_;
  TrackOptions options_;
  DlibLandmarker landmarker_;
  AamFitter fitter_;
  FaceWindow window_;
};

// One video with a FaceTracker of its own; Error naming the video when no frame has a face.
FaceTrack track_video(const std::filesystem::path& video, const AamModel& model, const TrackOptions& options,
                      const phonetics::Alignment* alignment = nullptr);

// X.track.csv -> X.pose.csv (any other name: the name with .pose.csv appended).
std::filesystem::path pose_path_for(const std::filesystem::path& track_path);
void write_poses(const std::filesystem::path& path, FrameRate fps, const std::vector<FramePose>& poses);
std::vector<FramePose> read_poses(const std::filesystem::path& path);

// The whole command: reads the model (and alignment), tracks, writes the track, its pose sidecar
// and, when asked, the landmarks. Returns the tracking summary for the user.
struct TrackFilesRequest {
  std::filesystem::path video, model, output, landmarks_output, alignment;
  TrackOptions options;
};
FaceTrack track_to_files(const TrackFilesRequest& request);
// What track_to_files writes, for a result tracked with `model` (the request's model file): the
// track with its metadata, its pose sidecar and, when asked, the landmarks.
void write_track_files(FaceTrack& result, const TrackFilesRequest& request, const AamModel& model);

}  // namespace lipmotion::face
