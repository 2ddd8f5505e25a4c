// Building an AAM from annotated images: Procrustes alignment, shape PCA, the mean shape's
// triangulation and reference frame, warped and normalised colour textures, texture PCA, and the
// combined model.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "face/aam_model.hpp"

namespace lipmotion::face {

struct AamBuildOptions {
  int points = 23;                 // 23 (the paper's scheme) or 68
  int params = 32;                 // combined parameters
  double shape_variance = 0.98;    // fraction the shape model keeps
  double texture_variance = 0.98;  // fraction the texture model keeps
  int max_texture_modes = 48;      // caps the model's size (3 * pixels * 4 bytes each)
  // Caps the reference frame's size, which sets the cost of every fit: faces larger than this
  // (720p, 1080p video) get a reference frame smaller by a whole factor, and are read through
  // FaceWindows scaled down by it, in building as in tracking.
  int max_texture_pixels = 10000;
  void validate() const;
};

struct AnnotatedImage {
  std::filesystem::path image_path;
  RgbImage image;
  Points points;  // in the model's scheme
};

// Every image in the folders (recursively; .png, .jpg, .jpeg) that has a .pts file of the same
// stem, with the points of `scheme`. Error when a folder is missing or holds no such pair.
std::vector<AnnotatedImage> load_annotated_images(const std::vector<std::filesystem::path>& dirs, PointScheme scheme);

struct AamBuildReport {
  std::size_t images = 0;
  int points = 0, triangles = 0, texture_pixels = 0;
  Eigen::Index shape_modes = 0, texture_modes = 0, params = 0;
  RetainedVariance retained;
  std::string summary() const;
};

AamModel build_aam(const std::vector<AnnotatedImage>& examples, const AamBuildOptions& options,
                   AamBuildReport* report = nullptr);

// The whole command: loads the folders' annotated images, builds, saves to `output`.
AamBuildReport build_aam_file(const std::vector<std::filesystem::path>& dirs, const std::filesystem::path& output,
                              const AamBuildOptions& options);

}  // namespace lipmotion::face
