// Large faces (720p, 1080p video): the FaceWindow that scales them down to the model's size, a
// model built from large faces (its reference frame capped), and a video without a face tracked
// as all lost rather than as an error.
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/aam_build.hpp"
#include "face/face_window.hpp"
#include "face/render.hpp"
#include "face/tracker.hpp"
#include "support/test_support.hpp"

namespace lipmotion::face {
namespace {

namespace fs = std::filesystem;
using testing::TempDirTest;

const AamModel& model() {
  static const AamModel m = AamModel::load(testing::shipped_model_file("face.aam"));
  return m;
}

// `image` with every pixel made a 2x2 block: a pixel centre (x, y) moves to (2x + 0.5, 2y + 0.5).
RgbImage doubled(const RgbImage& image) {
  RgbImage out(image.width * 2, image.height * 2);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) std::copy_n(image.at(x / 2, y / 2), 3, out.at(x, y));
  return out;
}
Points doubled(const Points& points) { return (2 * points.array() + 0.5).matrix(); }

// A face the model draws over its mean frame, with its points.
struct Drawn {
  RgbImage image;
  Points points;
  Eigen::VectorXd combined;
};
Drawn draw_face(const Eigen::VectorXd& combined, const Similarity& shift) {
  const AamModel& m = model();
  FaceRenderer renderer(m);
  Drawn d{m.mean_frame, {}, combined};
  renderer.draw(combined, m.mean_frame_pose.then(shift), m.mean_gain, m.mean_bias, d.image);
  d.points = renderer.last_points();
  return d;
}

TEST(FaceWindow, DownscalesByBlockMeans) {
  RgbImage image(6, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x)
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] = std::uint8_t(10 * x + 40 * y + c);
  RgbImage out;
  downscale_region(image.view(), 1, 0, 5, 4, 2, out);
  ASSERT_EQ(out.width, 2);  // the fifth column is an incomplete block
  ASSERT_EQ(out.height, 2);
  // The block of columns 1-2, rows 0-1: mean of 10, 20, 50, 60 (+ channel).
  EXPECT_EQ(out.at(0, 0)[0], 35);
  EXPECT_EQ(out.at(0, 0)[2], 37);
  EXPECT_EQ(out.at(1, 1)[0], 135);  // columns 3-4, rows 2-3: (110 + 120 + 150 + 160) / 4
}

TEST(FaceWindow, ScalesDownOnlyFacesWellAboveTheModelsSize) {
  EXPECT_EQ(window_factor(0.5), 1);
  EXPECT_EQ(window_factor(1.45), 1);
  EXPECT_EQ(window_factor(1.7), 2);
  EXPECT_EQ(window_factor(2.6), 3);
  const Drawn d = draw_face(Eigen::VectorXd::Zero(model().parameter_count()), {});
  FaceWindow window;
  window.frame(d.image.view(), d.points, 1.0);
  EXPECT_EQ(window.factor(), 1);
  EXPECT_EQ(window.view().pixels, d.image.view().pixels) << "the image itself, not a copy";

  const RgbImage big = doubled(d.image);
  window.frame(big.view(), doubled(d.points), 2.0);
  ASSERT_EQ(window.factor(), 2);
  EXPECT_LT(window.view().width, big.width);
  // A window pixel is the mean of its block, and to_image() puts it at the block's centre.
  const Eigen::Vector2d centre = window.to_image().apply(Eigen::Vector2d(10, 12));
  const int bx = int(centre.x() - 0.5), by = int(centre.y() - 0.5);
  for (int c = 0; c < 3; ++c) {
    const int mean =
        (big.at(bx, by)[c] + big.at(bx + 1, by)[c] + big.at(bx, by + 1)[c] + big.at(bx + 1, by + 1)[c] + 2) / 4;
    EXPECT_EQ(window.view().at(10, 12)[c], mean);
  }
}

TEST(FaceWindow, FitOfADoubledFaceMatchesTheFaceAtTheModelsSize) {
  const AamModel& m = model();
  Eigen::VectorXd c = Eigen::VectorXd::Zero(m.parameter_count());
  c(0) = 1.5 * std::sqrt(m.combined_variances(0));
  c(1) = -1.0 * std::sqrt(m.combined_variances(1));
  const Drawn d = draw_face(c, {1, 0, 0.7, -0.4});
  const RgbImage big = doubled(d.image);
  const Points big_points = doubled(d.points);

  AamFitter fitter(m);
  FaceWindow window;
  const auto [pose, params] = m.explain_points(big_points);
  window.frame(big.view(), big_points, pose.scale() / m.reference_pose.scale());
  ASSERT_EQ(window.factor(), 2);
  // Started a few pixels off, as the previous frame's fit would be.
  const Similarity start = pose.then({1, 0, 3, -2}).then(window.to_window());
  AamFit fit = fitter.fit(window.view(), params, start);
  const Points found = m.image_points(fit.shape_params, fit.pose.then(window.to_image()));
  const double eye = (big_points.row(0) - big_points.row(3)).norm();
  EXPECT_LT((found - big_points).rowwise().norm().mean() / eye, 0.01)
      << "mean point error, fraction of the eye distance";
  EXPECT_LT(fit.residual, 0.1);
}

TEST(AamBuildLargeFaces, CapsTheReferenceFrameByAWholeFactor) {
  const AamModel& m = model();
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  std::vector<AnnotatedImage> examples;
  for (int i = 0; i < 16; ++i) {
    Eigen::VectorXd c(m.parameter_count());
    for (Eigen::Index k = 0; k < c.size(); ++k) c(k) = normal(rng) * std::sqrt(m.combined_variances(k));
    const Drawn d = draw_face(c, {1, 0, normal(rng), normal(rng)});
    examples.push_back({{}, doubled(d.image), doubled(d.points)});
  }
  AamBuildOptions options;
  options.params = 10;
  options.max_texture_pixels = m.warp().pixel_count() * 3 / 2;
  AamBuildReport report;
  const AamModel built = build_aam(examples, options, &report);
  // Faces twice the shipped model's size: a reference frame halved, near the shipped one's.
  EXPECT_LE(report.texture_pixels, options.max_texture_pixels);
  EXPECT_NEAR(built.reference_pose.scale() / m.reference_pose.scale(), 1.0, 0.15);
  EXPECT_NEAR(double(report.texture_pixels) / m.warp().pixel_count(), 1.0, 0.3);
  // Without the cap, the reference frame has the faces' own size.
  options.max_texture_pixels = 100000;
  const AamModel full = build_aam(examples, options);
  EXPECT_NEAR(full.reference_pose.scale() / built.reference_pose.scale(), 2.0, 1e-9);
}

class FaceTrackerFaceless : public TempDirTest {};

TEST_F(FaceTrackerFaceless, AVideoWithoutAFaceIsAllLostNotAnError) {
  const fs::path grey = temp("grey.mp4");
  const std::string command =
      "ffmpeg -nostdin -v error -f lavfi -i color=c=gray:s=640x360:d=1:r=25 -pix_fmt yuv420p -y " + grey.string();
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "the ffmpeg CLI is not available";
  FaceTracker tracker(model(), TrackOptions{});
  const FaceTrack track = tracker.track(grey);
  EXPECT_FALSE(track.face_found());
  EXPECT_EQ(track.poses.size(), 25u);
  EXPECT_EQ(track.lost_frames, 25u);
  EXPECT_EQ(track.track.frames(), 25u);
  EXPECT_EQ(track.track.features.cols(), model().parameter_count());
  EXPECT_EQ(track.detections, 25u) << "dlib looks for the face on every frame while there is none";
  for (const auto& frame : track.landmarks.frames) EXPECT_FALSE(frame);
  EXPECT_THROW(track_video(grey, model(), TrackOptions{}), Error);
}

}  // namespace
}  // namespace lipmotion::face
