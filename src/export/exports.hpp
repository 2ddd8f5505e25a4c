// The exports a command writes beside its track or video (--cues, --visemes, --blendshapes,
// --landmarks-out): the request with its checks, and the session that loads what the exports
// need, opens every output before the command's work (so that a bad request fails at once) and
// writes them all from the clip's frames at its end, atomically.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "export/animation.hpp"
#include "export/exporters.hpp"
#include "face/aam_model.hpp"
#include "face/tracker.hpp"
#include "track/track.hpp"

namespace lipmotion::exports {

struct ExportRequest {
  std::filesystem::path cues, visemes, blendshapes;
  std::filesystem::path landmarks;      // the face's points per frame, in the video's pixels (*.landmarks.csv)
  std::string extended_shapes = "GHX";  // Rhubarb's --extendedShapes
  bool any() const { return !cues.empty() || !visemes.empty() || !blendshapes.empty() || !landmarks.empty(); }
  std::vector<std::filesystem::path> outputs() const;  // the ones given
  // UsageError: an unknown format, extended shapes other than G H X, two exports to one file.
  void validate() const;
};

// Where the mouth calibration comes from when the face model has none beside it: an error
// (generated faces), or the clip's own frames (a tracked video is the speaker's own face).
enum class MissingCalibration { fail, use_clip };

// Does nothing when the request asks for no export, so that a command makes one whatever it is asked.
class ExportSession {
 public:
  // Checks the request and where its outputs go (none may be one of `inputs`), and loads the
  // face model (`face_model`, else the speaker's: core/speaker_locator.hpp) and its mouth
  // calibration (mouth_calibration.hpp).
  ExportSession(const ExportRequest& request, const std::filesystem::path& face_model,
                const std::filesystem::path& speaker, const std::vector<std::filesystem::path>& inputs,
                MissingCalibration missing = MissingCalibration::fail);
  bool active() const { return request_.any(); }
  // Generated faces, drawn at the face model's mean frame pose (as animate's video draws them),
  // for a sound of `duration_seconds` (the cues end there) named in the cues' metadata.
  void write_generated(const track::Track& track, double duration_seconds, const std::filesystem::path& sound_file);
  // What `generate` wrote: its track file, for the phones of `labels` (.lab .json .TextGrid; the
  // cues end where they end) or, when empty, of a track (the cues end with its last frame).
  void write_generated_file(const std::filesystem::path& track_file, const std::filesystem::path& labels);
  // A tracked video's faces at their poses; the cues end at the video's end.
  void write_tracked(const track::Track& track, const std::vector<face::FramePose>& poses,
                     const std::filesystem::path& video);

 private:
  // `poses`: one for every frame, or one per frame.
  void write(const track::Track& track, const std::vector<face::Similarity>& poses, double duration_seconds,
             const std::filesystem::path& sound_file);

  ExportRequest request_;
  std::filesystem::path face_model_file_;
  face::AamModel model_;
  std::optional<MouthCalibration> calibration_;
  ShapeSet shape_set_;
};

// Keeps the frames a stream gives out, for the exports written at its end.
class FrameRecorder {
 public:
  explicit FrameRecorder(FrameRate fps) { track_.fps = fps; }
  void add(phonetics::PhoneId phone, const Eigen::VectorXd& features);
  // The frames as a track. Error when frames differed in size.
  track::Track take();
  std::size_t frames() const { return track_.phones.size(); }

 private:
  track::Track track_;
  std::vector<double> values_;
};

}  // namespace lipmotion::exports
