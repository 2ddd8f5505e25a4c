// Fitting the AAM to an image: the project-out inverse compositional algorithm (Matthews & Baker
// 2004, §4.2 and §5 for the global similarity), whose Gauss-Newton update is precomputed from the
// mean texture's gradient with the texture modes projected out, so that one iteration costs one
// warp of the image and one matrix-vector product. The converged shape and texture are then
// expressed in the combined parameters.
#pragma once

#include <Eigen/Core>

#include "face/aam_model.hpp"

namespace lipmotion::face {

struct AamFitOptions {
  int max_iterations = 30;
  double tolerance = 0.01;  // stop once no mesh vertex moves more than this many pixels
  double shape_limit = 3.0;  // shape parameters are kept within this many standard deviations
  void validate() const;
};

struct AamFit {
  Eigen::VectorXd shape_params;
  Similarity pose;  // normalised model frame -> image pixels
  Eigen::VectorXd texture_params;
  Eigen::VectorXd combined;
  double gain = 1, bias = 0;  // of the image texture: raw = gain * normalised + bias
  // RMS of the part of the normalised texture the model cannot explain: small for a face, large
  // when the fit has lost it.
  double residual = 0;
  int iterations = 0;
};

class AamFitter {
 public:
  explicit AamFitter(const AamModel& model, AamFitOptions options = {});
  AamFitter(const AamFitter&) = delete;
  AamFitter& operator=(const AamFitter&) = delete;

  // Fits starting from the given shape parameters and pose.
  AamFit fit(const ImageView& image, const Eigen::VectorXd& shape_params, const Similarity& pose);
  // Fits starting from landmark points (the model's scheme) in the image.
  AamFit fit_from_points(const ImageView& image, const Points& points);
  const AamModel& model() const { return model_; }

 private:
  // The texture under the mesh at `image_vertices`, normalised; returns (gain, bias).
  std::pair<double, double> sample_normalised(const ImageView& image, const Points& image_vertices);
  const AamModel& model_;
  AamFitOptions options_;
  Points reference_mean_;
  double reference_scale_ = 1;
  Eigen::MatrixXd jacobian_;               // 2N x (4 + ns): vertex motion per parameter, at the mean
  Eigen::MatrixXf update_;                 // (4 + ns) x 3P: Gauss-Newton step per texture error
  Eigen::VectorXd shape_sd_;               // per shape mode
  TextureVector texture_, error_;
};

}  // namespace lipmotion::face
