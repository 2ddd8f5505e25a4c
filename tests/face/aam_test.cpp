#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/aam_build.hpp"
#include "face/aam_fit.hpp"
#include "face/render.hpp"
#include "support/test_support.hpp"

namespace lipmotion::face {
namespace {

namespace fs = std::filesystem;
using testing::TempDirTest;

fs::path shipped_model() { return testing::shipped_model_file("face.aam"); }

const AamModel& model() {
  static const AamModel m = AamModel::load(shipped_model());
  return m;
}

// Combined parameters `amount` standard deviations along the leading modes, alternating in sign.
Eigen::VectorXd some_face(const AamModel& m, double amount, int modes) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(m.parameter_count());
  for (int k = 0; k < modes; ++k) c(k) = (k % 2 ? -amount : amount) * std::sqrt(m.combined_variances(k));
  return c;
}

class AamTest : public TempDirTest {};

TEST_F(AamTest, ShippedModelIsThePapers) {
  const AamModel& m = model();
  EXPECT_EQ(m.scheme, PointScheme::paper23);
  EXPECT_EQ(m.parameter_count(), 32);
  EXPECT_GT(m.retained.combined, 0.9);
  EXPECT_GT(m.warp().pixel_count(), 3000);
  // Combined modes are orthonormal.
  const Eigen::MatrixXd gram = m.combined_modes.transpose() * m.combined_modes;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(32, 32)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(AamTest, SaveLoadRoundTrip) {
  model().save(temp("copy.aam"));
  const AamModel back = AamModel::load(temp("copy.aam"));
  EXPECT_EQ(back.texture_mean, model().texture_mean);
  EXPECT_EQ(back.combined_modes, model().combined_modes);
  EXPECT_EQ(back.triangles, model().triangles);
  const Eigen::VectorXd c = some_face(model(), 1.0, 5);
  EXPECT_LT((back.shape_params_of(c) - model().shape_params_of(c)).norm(), 1e-12);
}

TEST_F(AamTest, RejectsCorruptTruncatedAndForeignFiles) {
  std::string bytes = testing::file_contents(shipped_model());
  const auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(temp(name), std::ios::binary) << content;
    return temp(name);
  };
  const auto message_of = [](const fs::path& path) {
    try {
      AamModel::load(path);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), path);
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_NE(message_of(write("flipped.aam", flipped)).find("checksum"), std::string::npos);
  EXPECT_NE(message_of(write("truncated.aam", bytes.substr(0, bytes.size() / 3))).find("corrupt"), std::string::npos);
  EXPECT_NE(message_of(write("text.aam", "hello, world\n")).find("not a lipmotion face model"), std::string::npos);
  EXPECT_NE(message_of(write("empty.aam", "")).find("not a lipmotion face model"), std::string::npos);
  EXPECT_THROW(AamModel::load(temp("missing.aam")), Error);
}

TEST_F(AamTest, RejectsModelsWithValuesOutOfRange) {
  // Each spoils one value of the shipped model, as the fuzzed models that crashed drawing did.
  const std::vector<std::pair<std::string, std::function<void(AamModel&)>>> spoilers = {
      {"the mean shape", [](AamModel& m) { m.mean_shape(3) = std::nan(""); }},
      {"the mean shape", [](AamModel& m) { m.mean_shape(3) = 1e6; }},
      {"a mode", [](AamModel& m) { m.shape_modes(4, 1) = INFINITY; }},
      {"a mode", [](AamModel& m) { m.texture_modes(7, 0) = std::nanf(""); }},
      {"a mode", [](AamModel& m) { m.combined_modes(0, 0) = 40; }},
      {"a variance", [](AamModel& m) { m.combined_variances(0) = -1; }},
      {"a texture value", [](AamModel& m) { m.texture_mean(5) = INFINITY; }},
      {"a scale or a pose", [](AamModel& m) { m.shape_weight = std::nan(""); }},
      {"a scale or a pose", [](AamModel& m) { m.mean_frame_pose.tx = INFINITY; }},
  };
  int index = 0;
  for (const auto& [reason, spoil] : spoilers) {
    AamModel spoilt = model();
    spoil(spoilt);
    const fs::path file = temp("spoilt" + std::to_string(index++) + ".aam");
    spoilt.save(file);
    try {
      AamModel::load(file);
      ADD_FAILURE() << "loaded with " << reason << " out of range";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(std::string(e.what()).find("corrupt face model (" + reason), std::string::npos) << e.what();
    }
  }
}

TEST_F(AamTest, FitRecoversTheParametersOfAFaceTheModelDrew) {
  const AamModel& m = model();
  const Eigen::VectorXd truth = some_face(m, 1.0, 10);
  const Similarity pose = m.mean_frame_pose.then({1, 0, 1.5, -1.0});
  RgbImage image = m.mean_frame;
  FaceRenderer renderer(m, /*blend_edge=*/false);
  renderer.draw(truth, pose, m.mean_gain, m.mean_bias, image);
  const Points true_points = renderer.last_points();

  // Start from the mean shape, a few pixels and percent off (scale and rotation about the face's
  // centre, which is the normalised frame's origin).
  AamFitter fitter(m);
  const Similarity start = Similarity::from_pose(1.04, 0.03, 0, 0).then(pose).then({1, 0, -2.5, 2});
  const Points start_points = m.image_points(Eigen::VectorXd::Zero(m.shape_mode_count()), start);
  const AamFit fit = fitter.fit(image.view(), Eigen::VectorXd::Zero(m.shape_mode_count()), start);
  const Points fitted = m.image_points(fit.shape_params, fit.pose);
  const double start_error = (start_points - true_points).rowwise().norm().mean();
  const double error = (fitted - true_points).rowwise().norm().mean();
  EXPECT_GT(start_error, 3.0);
  EXPECT_LT(error, 0.3) << "from " << start_error << " px";
  EXPECT_LT((fit.combined - truth).norm() / truth.norm(), 0.15);
  EXPECT_LT(fit.residual, 0.05);
  EXPECT_NEAR(fit.gain, m.mean_gain, 0.05 * m.mean_gain);
}

TEST_F(AamTest, OneGaussNewtonStepUndoesASmallDisplacement) {
  // The fit's precomputed Jacobian (template gradient times warp Jacobian) checked against what
  // the image really does: after one project-out step from a small displacement along each
  // similarity motion and each of the leading shape modes, at least half of it is gone. A
  // wrong sign, scale or vertex order in the analytic Jacobian would not do that.
  const AamModel& m = model();
  RgbImage image = m.mean_frame;
  FaceRenderer renderer(m, /*blend_edge=*/false);
  const Eigen::VectorXd mean_face = Eigen::VectorXd::Zero(m.parameter_count());
  renderer.draw(mean_face, m.mean_frame_pose, m.mean_gain, m.mean_bias, image);
  const Points truth = renderer.last_points();
  AamFitOptions one_step;
  one_step.max_iterations = 1;
  one_step.refine_iterations = 0;
  AamFitter fitter(m, one_step);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.shape_mode_count());
  const std::vector<Similarity> motions = {{1.02, 0, 0, 0}, {1, 0.02, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}};
  for (int j = 0; j < 4 + 3; ++j) {
    Similarity start = m.mean_frame_pose;
    Eigen::VectorXd params = zero;
    if (j < 2)
      start = motions[j].then(start);
    else if (j < 4)
      start = start.then({1, 0, j == 2 ? 1.5 : 0.0, j == 3 ? 1.5 : 0.0});
    else
      params(j - 4) = 1.2 * std::sqrt(m.shape_variances(j - 4));
    const double before = (m.image_points(params, start) - truth).rowwise().norm().mean();
    const AamFit fit = fitter.fit(image.view(), params, start);
    const double after = (m.image_points(fit.shape_params, fit.pose) - truth).rowwise().norm().mean();
    EXPECT_GT(before, 0.5) << "direction " << j;
    EXPECT_LT(after, 0.5 * before) << "direction " << j << ": " << before << " -> " << after << " px";
  }
}

TEST_F(AamTest, BuildsAModelFromAnnotatedImages) {
  // Faces drawn by the shipped model with known shapes are a training set with exact landmarks.
  const AamModel& m = model();
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  FaceRenderer renderer(m, /*blend_edge=*/false);
  std::vector<AnnotatedImage> examples;
  for (int i = 0; i < 24; ++i) {
    Eigen::VectorXd c(m.parameter_count());
    for (Eigen::Index k = 0; k < c.size(); ++k) c(k) = normal(rng) * std::sqrt(m.combined_variances(k));
    AnnotatedImage example;
    example.image = m.mean_frame;
    renderer.draw(c, m.mean_frame_pose.then({1, 0, normal(rng), normal(rng)}), m.mean_gain, m.mean_bias, example.image);
    example.points = renderer.last_points();
    examples.push_back(std::move(example));
  }
  AamBuildOptions options;
  options.params = 12;
  AamBuildReport report;
  const AamModel built = build_aam(examples, options, &report);
  EXPECT_EQ(report.images, 24u);
  EXPECT_EQ(built.parameter_count(), 12);
  EXPECT_EQ(built.triangles.size(), m.triangles.size());
  // Same mean shape up to the samples' spread, and the retained variance is reported.
  EXPECT_LT((built.mean_shape - m.mean_shape).norm(), 0.05);
  EXPECT_GT(report.retained.shape, 0.9);
  EXPECT_GT(report.retained.combined, 0.5);
  EXPECT_LE(report.retained.combined, 1.0);
  options.params = 1000;
  EXPECT_THROW(build_aam(examples, options), UsageError);
}

}  // namespace
}  // namespace lipmotion::face
