// Fitting the AAM to an image: the project-out inverse compositional algorithm (Matthews & Baker
// 2004, §4.2 and §5 for the global similarity), whose Gauss-Newton update is precomputed from the
// mean texture's gradient with the texture modes projected out, so that one iteration costs one
// warp of the image and one matrix-vector product. The converged shape and texture are then
// expressed in the combined parameters and refined in them: Gauss-Newton on the pose and the
// combined parameters with a Jacobian fixed at the mean (Cootes, Edwards & Taylor 2001 §4), each
// step kept only if it lowers the error, so that shape and texture agree with one face.
#pragma once

#include <Eigen/Core>

#include "face/aam_model.hpp"

namespace lipmotion::face {

struct AamFitOptions {
  int max_iterations = 5;      // project-out steps: they bring the mesh near; the refinement finishes
  double tolerance = 0.01;     // stop once no mesh vertex moves more than this many pixels
  double shape_limit = 3.0;    // shape parameters are kept within this many standard deviations
  int refine_iterations = 10;  // Gauss-Newton steps on the combined parameters after the fit
  void validate() const;
};

struct AamFit {
  Eigen::VectorXd shape_params;
  Similarity pose;  // normalised model frame -> image pixels
  Eigen::VectorXd texture_params;
  Eigen::VectorXd combined;
  double gain = 1, bias = 0;  // of the image texture: raw = gain * normalised + bias
  // RMS of the normalised texture's difference to the combined model's texture: small for a face,
  // large when the fit has lost it.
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
  // The constructor's steps, in order: what each precomputes for the fit.
  void set_vertex_jacobian();
  void set_interior_weights();
  Eigen::MatrixXf steepest_descent_images() const;
  void set_shape_update(const Eigen::MatrixXf& steepest);
  void set_refinement_update(const Eigen::MatrixXf& steepest);
  // The texture under the mesh at `image_vertices`, normalised; returns (gain, bias).
  std::pair<double, double> sample_normalised(const ImageView& image, const Points& image_vertices);
  // Refines pose and combined parameters; returns the final error's RMS.
  double refine(const ImageView& image, Similarity& placement, Eigen::VectorXd& combined);
  // Image vertices of a placement and shape parameters.
  Points vertices_of(const Similarity& placement, const Eigen::VectorXd& shape_params) const;
  const AamModel& model_;
  AamFitOptions options_;
  Points reference_mean_;
  double reference_scale_ = 1;
  Eigen::MatrixXd jacobian_;             // 2N x (4 + ns): vertex motion per parameter, at the mean
  Eigen::MatrixXf update_;               // (4 + ns) x 3P: Gauss-Newton step per texture error
  Eigen::MatrixXf refine_update_;        // (4 + nc) x 3P: the refinement's Gauss-Newton step
  Eigen::MatrixXf normalisation_basis_;  // 3P x 2, orthonormal: the constant and the mean texture
  Eigen::VectorXd shape_sd_;             // per shape mode
  TextureVector model_texture_;
  TextureVector fit_weight_;  // 1 for the texture values the fit reads, 0 near the edge
  TextureVector texture_, error_;
};

}  // namespace lipmotion::face
