// `aam annotate`: dlib's landmarks on a sample of video frames chosen to cover the variety of
// mouth and jaw shapes (farthest-point sampling in the space of aligned mouth and jaw points, not
// evenly in time), written as frame images and iBUG .pts files for `aam build`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "face/dlib_landmarks.hpp"
#include "face/landmarks.hpp"

namespace lipmotion::face {

struct AnnotateOptions {
  int frames = 200;         // frames to select in all
  int detect_every = 10;    // run the detector every this many frames; in between, the face box
                            // follows the previous frame's landmarks (the predictor alone is ~50x faster)
  std::filesystem::path predictor = default_shape_predictor_path();
  void validate() const;
};

// dlib's 68 points on every frame of a video (nullopt where no face was found), the detector run
// every `detect_every` frames and whenever the face was lost.
std::vector<std::optional<Points>> dlib_landmarks_of_video(const std::filesystem::path& video, DlibLandmarker& landmarker,
                                                           int detect_every);

// Indices of `count` shapes spread over the space of `features` (one row each): the one nearest
// the mean first, then each time the one farthest from all chosen so far. The `outlier_fraction`
// of shapes farthest from the mean (likely mistakes of the annotator) are never chosen.
std::vector<std::size_t> farthest_point_sample(const Eigen::MatrixXd& features, std::size_t count,
                                               double outlier_fraction = 0.01);

struct AnnotateReport {
  std::size_t media = 0;
  std::size_t frames_seen = 0;
  std::size_t frames_with_face = 0;
  std::size_t selected = 0;
  std::vector<std::filesystem::path> media_without_face;
  std::string summary() const;
};

// Media files, or folders searched recursively for video files.
std::vector<std::filesystem::path> expand_media_paths(const std::vector<std::filesystem::path>& paths);

AnnotateReport annotate_media(const std::vector<std::filesystem::path>& media, const std::filesystem::path& out_dir,
                              const AnnotateOptions& options);

}  // namespace lipmotion::face
