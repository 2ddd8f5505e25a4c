#include "face/aam_build.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "face/face_window.hpp"
#include "face/pca.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

void AamBuildOptions::validate() const {
  if (points != 23 && points != 68) throw UsageError(fmt::format("--points must be 23 or 68, not {}", points));
  if (params < 1 || params > 512) throw UsageError(fmt::format("--params must be between 1 and 512, not {}", params));
  if (!(shape_variance > 0 && shape_variance <= 1) || !(texture_variance > 0 && texture_variance <= 1))
    throw UsageError("variance fractions must be in (0, 1]");
  if (max_texture_modes < 1) throw UsageError("the texture model needs at least one mode");
  if (max_texture_pixels < 500)
    throw UsageError(fmt::format("--max-texture-pixels must be at least 500, not {}", max_texture_pixels));
}

std::vector<AnnotatedImage> load_annotated_images(const std::vector<fs::path>& dirs, PointScheme scheme) {
  std::vector<fs::path> images;
  for (const auto& dir : dirs) {
    if (!fs::is_directory(dir)) throw Error("not a folder of annotated images", dir);
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      const std::string ext = to_lower(entry.path().extension().string());
      if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
      fs::path pts = entry.path();
      pts.replace_extension(".pts");
      if (fs::exists(pts)) images.push_back(entry.path());
    }
  }
  std::sort(images.begin(), images.end());
  if (images.empty())
    throw Error("no images with .pts landmarks of the same name", dirs.empty() ? fs::path{} : dirs.front());
  std::vector<AnnotatedImage> examples(images.size());
  parallel_for(images.size(), [&](std::size_t i) {
    fs::path pts = images[i];
    pts.replace_extension(".pts");
    examples[i].image_path = images[i];
    examples[i].image = read_image(images[i]);
    try {
      examples[i].points = select_scheme_points(read_pts(pts), scheme);
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(e.what(), pts);
    }
  });
  return examples;
}

std::string AamBuildReport::summary() const {
  return fmt::format(
      "{} images, {} points, {} triangles, {} texture pixels; shape model {} modes ({:.1f}% of the variance), "
      "texture model {} modes ({:.1f}%), combined model {} parameters ({:.1f}%)",
      images, points, triangles, texture_pixels, shape_modes, 100 * retained.shape, texture_modes,
      100 * retained.texture, params, 100 * retained.combined);
}

namespace {

// The shape model: the shapes aligned by Procrustes analysis, and their PCA.
struct ShapeModel {
  ProcrustesResult procrustes;
  Eigen::MatrixXd samples;  // one aligned shape per row
  Pca pca;
};

ShapeModel fit_shape_model(const std::vector<Points>& shapes, const AamBuildOptions& options, AamModel& model) {
  ShapeModel shape{
      generalised_procrustes(shapes), Eigen::MatrixXd(Eigen::Index(shapes.size()), 2 * options.points), {}};
  for (std::size_t i = 0; i < shapes.size(); ++i)
    shape.samples.row(i) = as_vector(shape.procrustes.aligned[i]).transpose();
  PcaLimits limits;
  limits.variance_fraction = options.shape_variance;
  shape.pca = fit_pca(shape.samples, limits);
  model.mean_shape = as_vector(shape.procrustes.mean);
  model.shape_modes = shape.pca.modes;
  model.shape_variances = shape.pca.variances;
  return shape;
}

// The reference frame: the mean shape at the training faces' average size, one pixel in from the
// frame's top-left corner; for large faces, smaller by the whole factor that brings its pixels
// within the cap. Sets the model's triangles and reference pose; returns the warp onto it.
PiecewiseAffineWarp fit_reference_frame(const ProcrustesResult& procrustes, const AamBuildOptions& options,
                                        AamModel& model) {
  double size = 0;
  for (const auto& pose : procrustes.poses) size += pose.scale();
  size /= double(procrustes.poses.size());
  model.triangles = delaunay_triangulation(procrustes.mean * size);
  const auto warp_at = [&](double s) {
    const Eigen::RowVector2d low = (procrustes.mean * s).colwise().minCoeff();
    model.reference_pose = {s, 0, 2.0 - low.x(), 2.0 - low.y()};
    return PiecewiseAffineWarp(model.reference_pose.apply(procrustes.mean), model.triangles);
  };
  PiecewiseAffineWarp warp = warp_at(size);
  if (warp.pixel_count() > options.max_texture_pixels)
    warp = warp_at(size / std::ceil(std::sqrt(double(warp.pixel_count()) / options.max_texture_pixels)));
  return warp;
}

// The texture model: each image's pixels under its own shape, warped to the mean shape, lighting
// normalised, and their PCA.
struct TextureModel {
  Eigen::MatrixXd samples;  // one normalised texture per row
  Pca pca;
};

TextureModel fit_texture_model(const std::vector<AnnotatedImage>& examples, const ProcrustesResult& procrustes,
                               const PiecewiseAffineWarp& warp, const AamBuildOptions& options, AamModel& model) {
  const auto n = examples.size();
  const int texture_size = warp.pixel_count() * 3;
  TextureModel texture{Eigen::MatrixXd(Eigen::Index(n), texture_size), {}};
  std::vector<std::pair<double, double>> lighting(n);
  parallel_for(n, [&](std::size_t i) {
    TextureVector pixels(texture_size);
    FaceWindow window;
    window.frame(examples[i].image.view(), examples[i].points,
                 procrustes.poses[i].scale() / model.reference_pose.scale());
    warp.sample(window.view(), window.to_window().apply(examples[i].points), pixels.data());
    lighting[i] = normalise_texture(pixels.data(), texture_size);
    texture.samples.row(i) = pixels.cast<double>().transpose();
  });
  PcaLimits limits;
  limits.variance_fraction = options.texture_variance;
  limits.max_modes = options.max_texture_modes;
  texture.pca = fit_pca(texture.samples, limits);
  model.texture_mean = texture.pca.mean.cast<float>();
  model.texture_modes = texture.pca.modes.cast<float>();
  model.texture_variances = texture.pca.variances;
  model.mean_gain = model.mean_bias = 0;
  for (const auto& [gain, bias] : lighting) {
    model.mean_gain += gain / double(n);
    model.mean_bias += bias / double(n);
  }
  return texture;
}

// The combined model: shape parameters weighted so that a unit of shape change counts like the
// texture change it causes (Cootes et al. 2001 §3: r² = total texture / total shape variance).
// Returns each training image's combined parameters, one row each.
Eigen::MatrixXd fit_combined_model(const ShapeModel& shape, const TextureModel& texture, const AamBuildOptions& options,
                                   AamModel& model) {
  const auto n = shape.samples.rows();
  model.shape_weight = std::sqrt(texture.pca.variances.sum() / shape.pca.variances.sum());
  const Eigen::Index ns = shape.pca.mode_count(), nt = texture.pca.mode_count();
  if (ns + nt < options.params)
    throw Error(
        fmt::format("the shape and texture models have {} modes together, fewer than the {} parameters asked for "
                    "(annotate more frames)",
                    ns + nt, options.params));
  Eigen::MatrixXd combined_samples(n, ns + nt);
  for (Eigen::Index i = 0; i < n; ++i) {
    combined_samples.row(i).head(ns) =
        model.shape_weight * shape.pca.project(shape.samples.row(i).transpose()).transpose();
    combined_samples.row(i).tail(nt) = texture.pca.project(texture.samples.row(i).transpose()).transpose();
  }
  PcaLimits limits;
  limits.max_modes = options.params;
  limits.centre = false;  // both parts are already centred on the training set
  const Pca combined_pca = fit_pca(combined_samples, limits);
  if (combined_pca.mode_count() < options.params)
    throw Error(fmt::format("the training images support only {} combined parameters, not {} (annotate more frames)",
                            combined_pca.mode_count(), options.params));
  model.combined_modes = combined_pca.modes;
  model.combined_variances = combined_pca.variances;
  model.retained = {shape.pca.retained_fraction(), texture.pca.retained_fraction(), combined_pca.retained_fraction()};
  return combined_samples;
}

// The frame to draw on without a background: the training face nearest the mean.
void choose_mean_frame(const std::vector<AnnotatedImage>& examples, const ProcrustesResult& procrustes,
                       const Eigen::MatrixXd& combined_samples, AamModel& model) {
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < examples.size(); ++i) {
    const double d = combined_samples.row(Eigen::Index(i)).squaredNorm();
    if (d < best) best = d, nearest = i;
  }
  model.mean_frame = examples[nearest].image;
  model.mean_frame_pose = procrustes.poses[nearest];
}

}  // namespace

AamModel build_aam(const std::vector<AnnotatedImage>& examples, const AamBuildOptions& options,
                   AamBuildReport* report) {
  options.validate();
  const auto n = examples.size();
  if (n < 3) throw Error(fmt::format("a face model needs at least 3 annotated images, got {}", n));
  AamModel model;
  model.scheme = scheme_for_point_count(options.points);
  std::vector<Points> shapes;
  for (const auto& e : examples) {
    if (e.points.rows() != options.points)
      throw Error(fmt::format("has {} points, the model {}", e.points.rows(), options.points), e.image_path);
    shapes.push_back(e.points);
  }
  const ShapeModel shape = fit_shape_model(shapes, options, model);
  const PiecewiseAffineWarp warp = fit_reference_frame(shape.procrustes, options, model);
  const TextureModel texture = fit_texture_model(examples, shape.procrustes, warp, options, model);
  const Eigen::MatrixXd combined_samples = fit_combined_model(shape, texture, options, model);
  choose_mean_frame(examples, shape.procrustes, combined_samples, model);
  model.finish();

  if (report) {
    report->images = n;
    report->points = options.points;
    report->triangles = int(model.triangles.size());
    report->texture_pixels = warp.pixel_count();
    report->shape_modes = shape.pca.mode_count();
    report->texture_modes = texture.pca.mode_count();
    report->params = model.parameter_count();
    report->retained = model.retained;
  }
  return model;
}

AamBuildReport build_aam_file(const std::vector<fs::path>& dirs, const fs::path& output,
                              const AamBuildOptions& options) {
  options.validate();
  ensure_not_an_input(output, dirs);
  const auto examples = load_annotated_images(dirs, scheme_for_point_count(options.points));
  AamBuildReport report;
  const AamModel model = build_aam(examples, options, &report);
  model.save(output);
  return report;
}

}  // namespace lipmotion::face
