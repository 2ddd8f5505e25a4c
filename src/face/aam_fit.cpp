#include "face/aam_fit.hpp"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "core/error.hpp"

namespace lipmotion::face {

void AamFitOptions::validate() const {
  if (max_iterations < 1 || max_iterations > 1000)
    throw UsageError(fmt::format("fit iterations must be 1..1000, not {}", max_iterations));
  if (!(tolerance > 0)) throw UsageError("the fit tolerance must be positive");
  if (!(shape_limit > 0)) throw UsageError("the shape limit must be positive");
}

AamFitter::AamFitter(const AamModel& model, AamFitOptions options) : model_(model), options_(options) {
  options_.validate();
  reference_mean_ = model.warp().reference();
  reference_scale_ = model.reference_pose.scale();
  shape_sd_ = model.shape_variances.cwiseSqrt();
  set_vertex_jacobian();
  set_interior_weights();
  const Eigen::MatrixXf steepest = fit_weight_.asDiagonal() * steepest_descent_images();
  set_shape_update(steepest);
  set_refinement_update(steepest);
  const int size = model.texture_size();
  model_texture_.resize(size);
  texture_.resize(size);
  error_.resize(size);
}

void AamFitter::set_vertex_jacobian() {
  // Vertex motion per parameter: the similarity's generators about the mean's centroid (scale
  // and rotation, x and y shifts), then the shape modes in reference pixels.
  const int n = model_.point_total();
  const Eigen::Index ns = model_.shape_mode_count();
  jacobian_.resize(2 * n, 4 + ns);
  const Eigen::RowVector2d centre = reference_mean_.colwise().mean();
  for (int i = 0; i < n; ++i) {
    const double x = reference_mean_(i, 0) - centre.x(), y = reference_mean_(i, 1) - centre.y();
    jacobian_.row(2 * i) << x, -y, 1, 0;
    jacobian_.row(2 * i + 1) << y, x, 0, 1;
  }
  jacobian_.rightCols(ns) = reference_scale_ * model_.shape_modes;
}

Eigen::MatrixXf AamFitter::steepest_descent_images() const {
  // The mean texture's gradient in the reference frame (central differences; the ring of
  // spread texture around the mesh stands in for the neighbours beyond its edge), times the
  // warp's Jacobian (the barycentric weights of a pixel spread its vertices' motion over it).
  const PiecewiseAffineWarp& warp = model_.warp();
  const Eigen::Index m = jacobian_.cols();
  std::vector<float> dense;
  warp.spread(model_.texture_mean.data(), dense);
  const int width = warp.width();
  const auto value = [&](int x, int y, int c) { return dense[(std::size_t(y) * width + x) * 3 + c]; };
  Eigen::MatrixXf steepest(model_.texture_size(), m);
  for (std::size_t t = 0; t < warp.triangles().size(); ++t) {
    const Triangle& tri = warp.triangles()[t];
    for (int k = warp.triangle_begin(int(t)); k < warp.triangle_begin(int(t) + 1); ++k) {
      const Eigen::Vector3f& w = warp.barycentric(k);
      Eigen::RowVectorXd dx = Eigen::RowVectorXd::Zero(m), dy = Eigen::RowVectorXd::Zero(m);
      for (int v = 0; v < 3; ++v) {
        dx += double(w(v)) * jacobian_.row(2 * tri[v]);
        dy += double(w(v)) * jacobian_.row(2 * tri[v] + 1);
      }
      const int x = warp.pixel_x(k), y = warp.pixel_y(k);
      for (int c = 0; c < 3; ++c) {
        const double gx = 0.5 * (value(x + 1, y, c) - value(x - 1, y, c));
        const double gy = 0.5 * (value(x, y + 1, c) - value(x, y - 1, c));
        steepest.row(3 * k + c) = (gx * dx + gy * dy).cast<float>();
      }
    }
  }
  return steepest;
}

void AamFitter::set_interior_weights() {
  // Pixels near the mesh's edge mix face and whatever lies beyond it (background, neck, hair), in
  // training and in every new image alike: they would pull the outline towards the edges the
  // image happens to have there. The fit reads only the pixels at least kEdge pixels inside.
  constexpr int kEdge = 2;
  const PiecewiseAffineWarp& warp = model_.warp();
  fit_weight_ = TextureVector::Ones(model_.texture_size());
  for (int k = 0; k < warp.pixel_count(); ++k) {
    const int x = warp.pixel_x(k), y = warp.pixel_y(k);
    bool interior = true;
    for (int dy = -kEdge; dy <= kEdge && interior; ++dy)
      for (int dx = -kEdge; dx <= kEdge && interior; ++dx) {
        const int nx = x + dx, ny = y + dy;
        interior = nx >= 0 && ny >= 0 && nx < warp.width() && ny < warp.height() && warp.pixel_index(nx, ny) >= 0;
      }
    if (!interior) fit_weight_.segment<3>(3 * k).setZero();
  }
}

void AamFitter::set_shape_update(const Eigen::MatrixXf& steepest) {
  // Project out the appearance subspace: the texture modes, and the constant and the mean that
  // the texture normalisation removes.
  const int size = model_.texture_size();
  Eigen::MatrixXd basis(size, model_.texture_mode_count() + 2);
  basis.leftCols(model_.texture_mode_count()) = model_.texture_modes.cast<double>();
  basis.col(basis.cols() - 2).setOnes();
  basis.col(basis.cols() - 1) = model_.texture_mean.cast<double>();
  basis = fit_weight_.cast<double>().asDiagonal() * basis;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(basis);
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(size, basis.cols());
  Eigen::MatrixXd sd = steepest.cast<double>();
  sd -= q * (q.transpose() * sd);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(sd.transpose() * sd);
  if (ldlt.info() != Eigen::Success) throw Error("the face model's fitting Hessian is singular");
  update_ = ldlt.solve(sd.transpose()).cast<float>();
}

void AamFitter::set_refinement_update(const Eigen::MatrixXf& steepest) {
  // The refinement's Jacobian: the similarity's steepest-descent images and, per combined
  // parameter, the image change its shape causes less the texture change it makes; with the
  // directions the texture normalisation removes projected out.
  const int size = model_.texture_size();
  const Eigen::Index ns = model_.shape_mode_count(), nc = model_.parameter_count();
  Eigen::MatrixXd combined_jacobian(size, 4 + nc);
  combined_jacobian.leftCols(4) = steepest.leftCols(4).cast<double>();
  combined_jacobian.rightCols(nc) =
      steepest.rightCols(ns).cast<double>() * model_.combined_shape_basis() -
      fit_weight_.cast<double>().asDiagonal() * model_.combined_texture_basis().cast<double>();
  Eigen::MatrixXd normalisation(size, 2);
  normalisation.col(0) = fit_weight_.cast<double>();
  normalisation.col(1) = fit_weight_.cast<double>().cwiseProduct(model_.texture_mean.cast<double>());
  const Eigen::HouseholderQR<Eigen::MatrixXd> nqr(normalisation);
  const Eigen::MatrixXd nq = nqr.householderQ() * Eigen::MatrixXd::Identity(size, 2);
  normalisation_basis_ = nq.cast<float>();
  combined_jacobian -= nq * (nq.transpose() * combined_jacobian);
  const Eigen::LDLT<Eigen::MatrixXd> refine_ldlt(combined_jacobian.transpose() * combined_jacobian);
  if (refine_ldlt.info() != Eigen::Success) throw Error("the face model's refinement Hessian is singular");
  refine_update_ = refine_ldlt.solve(combined_jacobian.transpose()).cast<float>();
}

Points AamFitter::vertices_of(const Similarity& placement, const Eigen::VectorXd& shape_params) const {
  Points local = reference_mean_;
  as_vector(local) += reference_scale_ * (model_.shape_modes * shape_params);
  return placement.apply(local);
}

double AamFitter::refine(const ImageView& image, Similarity& placement, Eigen::VectorXd& combined) {
  // A step that lowers the error by less than this fraction ends the refinement: the fit has
  // settled, and later steps move the points by hundredths of a pixel.
  constexpr double kSettled = 0.002;
  const Eigen::RowVector2d centre = reference_mean_.colwise().mean();
  const auto error_of = [&](const Similarity& where, const Eigen::VectorXd& c) {
    sample_normalised(image, vertices_of(where, model_.shape_params_of(c)));
    model_.texture_of(c, model_texture_.data());
    error_ = (texture_ - model_texture_).cwiseProduct(fit_weight_);
    // The normalisation fixes the texture's mean and spread, not the model's: compare what
    // remains after removing those directions.
    error_ -= normalisation_basis_ * (normalisation_basis_.transpose() * error_);
    return double(error_.squaredNorm());
  };
  double error = error_of(placement, combined);
  for (int iteration = 0; iteration < options_.refine_iterations; ++iteration) {
    const Eigen::VectorXd step = -(refine_update_ * error_).cast<double>();
    // The similarity step is a small motion of the reference frame about the mean's centre.
    const double da = step(0), db = step(1);
    const Similarity motion{1 + da, db, step(2) - da * centre.x() + db * centre.y(),
                            step(3) - db * centre.x() - da * centre.y()};
    const Similarity next_placement = motion.then(placement);
    const Eigen::VectorXd next_combined = combined + step.tail(combined.size());
    const TextureVector kept = error_;
    const double next_error = error_of(next_placement, next_combined);
    if (!(next_error < error)) {
      error_ = kept;
      break;
    }
    const bool settled = error - next_error < kSettled * error;
    error = next_error;
    placement = next_placement;
    combined = next_combined;
    if (settled) break;
  }
  // The residual reported is the difference itself, the normalisation's directions included: a
  // flat patch of image normalises to zero and differs from every face by its whole texture,
  // where the projected error would be blind to it.
  sample_normalised(image, vertices_of(placement, model_.shape_params_of(combined)));
  model_.texture_of(combined, model_texture_.data());
  error_ = (texture_ - model_texture_).cwiseProduct(fit_weight_);
  return std::sqrt(double(error_.squaredNorm()) / double(fit_weight_.sum()));
}

std::pair<double, double> AamFitter::sample_normalised(const ImageView& image, const Points& image_vertices) {
  model_.warp().sample(image, image_vertices, texture_.data());
  return normalise_texture(texture_.data(), int(texture_.size()));
}

AamFit AamFitter::fit_from_points(const ImageView& image, const Points& points) {
  auto [pose, params] = model_.explain_points(points);
  return fit(image, params, pose);
}

AamFit AamFitter::fit(const ImageView& image, const Eigen::VectorXd& shape_params, const Similarity& pose) {
  const int n = model_.point_total();
  const Similarity to_reference = model_.reference_pose;
  // The current warp: reference mesh -> image, as a similarity and the shape parameters.
  Similarity placement = to_reference.inverse().then(pose);
  Eigen::VectorXd params = shape_params;
  const auto image_vertices = [&] { return vertices_of(placement, params); };

  AamFit result;
  Points current = image_vertices();
  Points composed(n, 2);
  Eigen::VectorXd step;
  for (result.iterations = 0; result.iterations < options_.max_iterations;) {
    ++result.iterations;
    sample_normalised(image, current);
    error_ = (texture_ - model_.texture_mean).cwiseProduct(fit_weight_);
    step = (update_ * error_).cast<double>();
    // Inverse composition: the mean mesh moved by the inverse step, carried through the current
    // warp (each vertex by the average affine map of the triangles around it).
    Eigen::VectorXd inverse_step = -(jacobian_ * step);
    const auto& triangles = model_.warp().triangles();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d moved = reference_mean_.row(i).transpose() + inverse_step.segment<2>(2 * i);
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      const auto& around = model_.warp().triangles_of_vertex()[i];
      for (int t : around) {
        const Triangle& tri = triangles[t];
        const auto affine =
            triangle_affine(reference_mean_.row(tri[0]).transpose(), reference_mean_.row(tri[1]).transpose(),
                            reference_mean_.row(tri[2]).transpose(), current.row(tri[0]).transpose(),
                            current.row(tri[1]).transpose(), current.row(tri[2]).transpose());
        sum += affine.leftCols<2>() * moved + affine.col(2);
      }
      composed.row(i) = (sum / double(around.size())).transpose();
    }
    // Back to a similarity and shape parameters (the shape modes are orthogonal to the
    // similarity's motions, so a Procrustes fit and a projection separate them).
    placement = fit_similarity(reference_mean_, composed);
    const Points local = placement.inverse().apply(composed);
    params = model_.shape_modes.transpose() * (as_vector(local) - as_vector(reference_mean_)) / reference_scale_;
    params = params.cwiseMax(-options_.shape_limit * shape_sd_).cwiseMin(options_.shape_limit * shape_sd_);
    const Points next = image_vertices();
    const double moved = (next - current).rowwise().norm().maxCoeff();
    current = next;
    if (!std::isfinite(moved)) throw Error("the face fit diverged");
    if (moved < options_.tolerance) break;
  }

  sample_normalised(image, current);
  error_ = texture_ - model_.texture_mean;
  const Eigen::VectorXd texture_params = (model_.texture_modes.transpose() * error_).cast<double>();
  Eigen::VectorXd combined = model_.combined_of(params, texture_params);
  result.residual = refine(image, placement, combined);
  result.combined = combined;
  result.shape_params = model_.shape_params_of(combined);
  result.pose = to_reference.then(placement);
  const auto [gain, bias] = sample_normalised(image, vertices_of(placement, result.shape_params));
  result.gain = gain;
  result.bias = bias;
  error_ = texture_ - model_.texture_mean;
  result.texture_params = (model_.texture_modes.transpose() * error_).cast<double>();
  return result;
}

}  // namespace lipmotion::face
