// `aam annotate`: dlib's landmarks on a sample of video frames chosen to cover the variety of
// mouth and jaw shapes (farthest-point sampling in the space of aligned mouth and jaw points, not
// evenly in time), written as frame images and iBUG .pts files for `aam build`.
//
// The sample is drawn from every `sample_every`-th frame: consecutive frames of a video look
// alike, so a few times more candidates than frames to select cover the shapes as well as every
// frame would, at a fraction of dlib's cost (which at 720p outweighs decoding).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "face/dlib_landmarks.hpp"
#include "face/landmarks.hpp"

namespace lipmotion::face {

struct AnnotateOptions {
  int frames = 200;                      // frames to select in all
  int detect_every = 10;                 // run the detector every this many frames; in between, the face box
                                         // follows the previous frame's landmarks (docs/FACE_MODEL.md, "Decisions")
  int sample_every = 0;                  // candidates: every this many frames; 0: automatic (see sample_step)
  int detect_size = kDefaultDetectSize;  // longer side of the frames dlib's detector sees
  std::filesystem::path predictor = default_shape_predictor_path();
  void validate() const;
};

// The automatic sample_every: the largest step that still leaves kCandidatesPerFrame candidates
// per frame to select among `total_frames` (at least 1).
inline constexpr int kCandidatesPerFrame = 8;
int sample_step(std::int64_t total_frames, int frames);

// dlib's 68 points on every `every`-th frame of a video (frames 0, every, 2 every, …), one entry
// per frame: nullopt where no face was found and on the frames skipped. The detector runs when at
// least `detect_every` frames have passed since it last did, and whenever the face was lost.
std::vector<std::optional<Points>> dlib_landmarks_of_video(const std::filesystem::path& video,
                                                           DlibLandmarker& landmarker, int detect_every, int every = 1);

// work(i, landmarker) for every i < count on every core (no more workers than items), each worker
// with a landmarker of its own (dlib's are not thread-safe) taking the next item as it frees up;
// a progress bar labelled `label` advances after each item. `loaded`, when given (made from the
// same predictor and detect size), is the first worker's: the predictor takes a while to load.
void for_each_with_landmarker(std::size_t count, const std::string& label, const std::filesystem::path& predictor,
                              int detect_size, const std::function<void(std::size_t, DlibLandmarker&)>& work,
                              DlibLandmarker* loaded = nullptr);

// Indices of `count` shapes spread over the space of `features` (one row each): the one nearest
// the mean first, then each time the one farthest from all chosen so far. The `outlier_fraction`
// of shapes farthest from the mean (likely mistakes of the annotator) are never chosen.
std::vector<std::size_t> farthest_point_sample(const Eigen::MatrixXd& features, std::size_t count,
                                               double outlier_fraction = 0.01);

struct AnnotateReport {
  std::size_t media = 0;
  std::size_t frames_seen = 0;
  int sample_every = 1;              // the step used
  std::size_t frames_annotated = 0;  // frames dlib ran on (every sample_every-th)
  std::size_t frames_with_face = 0;  // of those
  std::size_t selected = 0;
  std::vector<std::filesystem::path> media_without_face;  // none of their annotated frames has a face
  std::string summary() const;
};

// Media files, or folders searched recursively for video files.
std::vector<std::filesystem::path> expand_media_paths(const std::vector<std::filesystem::path>& paths);

AnnotateReport annotate_media(const std::vector<std::filesystem::path>& media, const std::filesystem::path& out_dir,
                              const AnnotateOptions& options);

// annotate_media() in its parts, for callers that keep each clip's landmarks (a speaker build
// adding clips): the step between candidate frames (options.sample_every, or sample_step() of
// the clips' frames), one clip's landmarks (dlib_landmarks_of_video with the options' detector),
// and the selection and writing from every clip's landmarks.
int annotation_step(const std::vector<std::filesystem::path>& media, const AnnotateOptions& options);
std::vector<std::optional<Points>> annotation_landmarks(const std::filesystem::path& media, DlibLandmarker& landmarker,
                                                        const AnnotateOptions& options, int step);
AnnotateReport annotate_from_landmarks(const std::vector<std::filesystem::path>& media,
                                       const std::vector<std::vector<std::optional<Points>>>& landmarks, int step,
                                       const std::filesystem::path& out_dir, const AnnotateOptions& options);

}  // namespace lipmotion::face
