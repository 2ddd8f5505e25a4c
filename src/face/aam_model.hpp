// The Active Appearance Model (Cootes, Edwards & Taylor 2001): a linear shape model over
// Procrustes-aligned landmarks, a linear colour texture model over the pixels inside the mean
// shape, and the combined model whose parameters describe both at once. A face's features are
// its combined parameters; its pose (where the face is in the image) and its texture's
// gain and bias (the lighting) are kept beside them.
#pragma once

#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "face/image.hpp"
#include "face/landmarks.hpp"
#include "face/procrustes.hpp"
#include "face/warp.hpp"
#include "track/track.hpp"

namespace lipmotion::face {

using TextureVector = Eigen::VectorXf;  // pixel_count() * 3 values, RGB interleaved
using TextureModes = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;

struct RetainedVariance {
  double shape = 0, texture = 0, combined = 0;  // fraction of the training variance each keeps
};

class AamModel {
 public:
  PointScheme scheme = PointScheme::paper23;
  // Shape model, in the normalised frame of the Procrustes mean (centred, unit norm).
  Eigen::VectorXd mean_shape;       // 2N
  Eigen::MatrixXd shape_modes;      // 2N x ns, orthonormal
  Eigen::VectorXd shape_variances;  // ns
  // Normalised shape coordinates -> reference-frame pixels (a scale and a shift).
  Similarity reference_pose;
  std::vector<Triangle> triangles;
  // Texture model over normalised textures (zero mean and unit variance over all values).
  TextureVector texture_mean;
  TextureModes texture_modes;         // 3P x nt, orthonormal
  Eigen::VectorXd texture_variances;  // nt
  // Combined model over [shape_weight * shape params; texture params].
  double shape_weight = 1;
  Eigen::MatrixXd combined_modes;      // (ns + nt) x nc, orthonormal
  Eigen::VectorXd combined_variances;  // nc
  // The typical lighting of the training textures: raw = gain * normalised + bias.
  double mean_gain = 1, mean_bias = 0;
  // A training frame near the mean shape, to draw on when no background is given, and the pose
  // of the face in it.
  RgbImage mean_frame;
  Similarity mean_frame_pose;
  RetainedVariance retained;

  // Builds what is derived from the stored parts (the warp tables, the combined bases); called
  // by the builder and by load().
  void finish();

  int point_total() const { return int(mean_shape.size() / 2); }
  Eigen::Index shape_mode_count() const { return shape_modes.cols(); }
  Eigen::Index texture_mode_count() const { return texture_modes.cols(); }
  Eigen::Index parameter_count() const { return combined_modes.cols(); }
  const PiecewiseAffineWarp& warp() const { return warp_; }
  int texture_size() const { return warp_.pixel_count() * 3; }

  // Shape parameters -> points in the normalised frame, and placed by `pose` in an image.
  Points normalised_points(const Eigen::VectorXd& shape_params) const;
  Points image_points(const Eigen::VectorXd& shape_params, const Similarity& pose) const;
  // Points -> (pose, shape parameters): the pose by Procrustes, the parameters by projection.
  std::pair<Similarity, Eigen::VectorXd> explain_points(const Points& image_points) const;

  // Combined parameters -> shape parameters and normalised texture.
  Eigen::VectorXd shape_params_of(const Eigen::VectorXd& combined) const;
  void texture_of(const Eigen::VectorXd& combined, float* normalised_texture) const;
  // The combined parameters closest (least squares in the weighted space) to these.
  Eigen::VectorXd combined_of(const Eigen::VectorXd& shape_params, const Eigen::VectorXd& texture_params) const;

  const Eigen::MatrixXd& combined_shape_basis() const { return combined_shape_basis_; }
  const TextureModes& combined_texture_basis() const { return combined_texture_basis_; }

  // Versioned binary file with a checksum; load() rejects anything else with a clear error.
  void save(const std::filesystem::path& path) const;
  static AamModel load(const std::filesystem::path& path);
  // The model's identity, "fnv1a64:" and its file's checksum in hex, set by load():
  // tracks record it (`# face_model_id=`) and dynamics models trained on them carry it, so that
  // a face model and a dynamics model that were not made together are refused.
  const std::string& id() const { return id_; }

 private:
  PiecewiseAffineWarp warp_;
  std::string id_;
  Eigen::MatrixXd combined_shape_basis_;  // 2N x nc: combined -> shape params
  TextureModes combined_texture_basis_;   // 3P x nc: combined -> normalised texture
};

// Error naming `track_file` when the track records a face model other than `model` (its
// `face_model_id`, written by aam track and by generation from a dynamics model trained on such tracks).
void check_made_for(const track::Track& track, const AamModel& model, const std::filesystem::path& model_file,
                    const std::filesystem::path& track_file);

// Normalises a raw texture in place to zero mean and unit variance; returns (gain, bias).
std::pair<double, double> normalise_texture(float* texture, int size);

}  // namespace lipmotion::face
