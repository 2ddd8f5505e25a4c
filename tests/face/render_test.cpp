// The renderer's edge: no backdrop inside the face outline whatever the drawn jaw does, and a
// feathered band outside it.
#include "face/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "face/aam_model.hpp"
#include "media/video_decoder.hpp"
#include "support/test_support.hpp"
#include "track/track_io.hpp"

namespace lipmotion::face {
namespace {

const AamModel& model() {
  static const AamModel m = AamModel::load(testing::shipped_model_file("face.aam"));
  return m;
}

// Faces whose jaws differ from the background frame's: another clip's tracked frames, and the
// leading modes pushed 2.5 standard deviations either way.
std::vector<Eigen::VectorXd> other_faces(const AamModel& m) {
  const track::Track other = track::read_track(testing::sample_dir() / "tracks" / "lgif2p.track.csv");
  std::vector<Eigen::VectorXd> faces;
  for (std::size_t f = 0; f < other.frames(); f += 6) faces.push_back(other.features.row(Eigen::Index(f)).transpose());
  for (int k = 0; k < 4; ++k)
    for (double sign : {-1.0, 1.0}) {
      Eigen::VectorXd c = Eigen::VectorXd::Zero(m.parameter_count());
      c(k) = sign * 2.5 * std::sqrt(m.combined_variances(k));
      faces.push_back(c);
    }
  return faces;
}

// Chromaticity: colour without brightness, so that dark parts of the face (eyes, the open mouth)
// are not mistaken for a dark backdrop.
Eigen::Vector3d chroma(const std::uint8_t* p) {
  const double sum = double(p[0]) + double(p[1]) + double(p[2]) + 1.0;
  return Eigen::Vector3d(p[0], p[1], p[2]) / sum;
}

// A pixel shows the backdrop when its colour is this far from the face's mean towards the backdrop's.
constexpr double kTowardsBackdrop = 0.5;

struct Seam {
  std::size_t backdrop = 0, inside = 0;
};

// Pixels inside the outline whose colour lies towards the backdrop's (kTowardsBackdrop) where the
// target under them does not: a sliver of backdrop drawn over the target's face.
Seam backdrop_inside_outline(const FaceRenderer& renderer, const RgbImage& image, const RgbImage& target,
                             const Eigen::Vector3d& backdrop) {
  const Points& points = renderer.last_points();
  std::vector<std::pair<const std::uint8_t*, const std::uint8_t*>> inside;  // (drawn, target)
  Eigen::Vector3d face = Eigen::Vector3d::Zero();
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (inside_outline(points, renderer.outline(), x, y)) {
        const std::uint8_t* p = image.at(x, y);
        inside.emplace_back(p, target.at(x, y));
        face += chroma(p);
      }
  face /= double(inside.size());
  Seam seam;
  seam.inside = inside.size();
  const Eigen::Vector3d axis = backdrop - face;
  const auto towards_backdrop = [&](const std::uint8_t* p) {
    return (chroma(p) - face).dot(axis) > kTowardsBackdrop * axis.squaredNorm();
  };
  for (const auto& [drawn, under] : inside)
    seam.backdrop += towards_backdrop(drawn) && !towards_backdrop(under) ? 1 : 0;
  return seam;
}

TEST(Render, HardlyAnyBackdropInsideTheFaceOutlineWhateverTheJaw) {
  const AamModel& m = model();
  const media::VideoFrame background = media::read_video_frames(testing::sample_video("bbie9s"))[40];
  const FramePose pose = read_poses(testing::sample_dir() / "tracks" / "bbie9s.pose.csv")[40];
  Eigen::Vector3d backdrop = Eigen::Vector3d::Zero();
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) backdrop += chroma(background.pixel(x, y)) / 256.0;
  FaceRenderer blended(m), unblended(m, /*blend_edge=*/false);
  Seam blended_seam, unblended_seam;
  for (const Eigen::VectorXd& face : other_faces(m)) {
    for (auto [renderer, seam] : {std::pair{&blended, &blended_seam}, std::pair{&unblended, &unblended_seam}}) {
      const RgbImage target = RgbImage::copy_of(view_of(background));
      RgbImage image = target;
      renderer->draw(face, pose.pose, pose.gain, pose.bias, image);
      const Seam s = backdrop_inside_outline(*renderer, image, target, backdrop);
      seam->backdrop += s.backdrop;
      seam->inside += s.inside;
    }
  }
  RecordProperty("unblended_seam_pixels", int(unblended_seam.backdrop));
  RecordProperty("outline_pixels", int(unblended_seam.inside));
  std::cout << "backdrop-coloured pixels inside the outline: unblended " << unblended_seam.backdrop << " of "
            << unblended_seam.inside << ", blended " << blended_seam.backdrop << " of " << blended_seam.inside << "\n";
  // A few contour pixels over a target that is itself half backdrop there remain.
  EXPECT_GT(unblended_seam.backdrop, 0u) << "the seam this test looks for is not there to find";
  EXPECT_LE(10 * blended_seam.backdrop, unblended_seam.backdrop);
  EXPECT_LT(double(blended_seam.backdrop), 1e-4 * double(blended_seam.inside));
}

TEST(Render, InsideTheOutlineNothingIsCopiedFromTheTargetAndOutsideItFades) {
  const AamModel& m = model();
  FaceRenderer renderer(m);
  const Eigen::VectorXd face = other_faces(m).back();
  RgbImage green(m.mean_frame.width, m.mean_frame.height), magenta(m.mean_frame.width, m.mean_frame.height);
  for (std::size_t i = 0; i < green.pixels.size(); i += 3) {
    green.pixels[i + 1] = 255;
    magenta.pixels[i] = magenta.pixels[i + 2] = 255;
  }
  renderer.draw(face, m.mean_frame_pose, m.mean_gain, m.mean_bias, green);
  renderer.draw(face, m.mean_frame_pose, m.mean_gain, m.mean_bias, magenta);
  const Points& points = renderer.last_points();
  std::size_t inside = 0, band = 0, far_unchanged = 0, far = 0;
  for (int y = 0; y < green.height; ++y)
    for (int x = 0; x < green.width; ++x) {
      const bool differs = !std::equal(green.at(x, y), green.at(x, y) + 3, magenta.at(x, y));
      if (inside_outline(points, renderer.outline(), x, y)) {
        ++inside;
        const std::uint8_t* g = green.at(x, y);
        const std::uint8_t* p = magenta.at(x, y);
        EXPECT_FALSE(g[0] == 0 && g[1] == 255 && g[2] == 0)
            << "(" << x << ", " << y << ") inside the outline shows the target";
        EXPECT_FALSE(p[0] == 255 && p[1] == 0 && p[2] == 255)
            << "(" << x << ", " << y << ") inside the outline shows the target";
      } else if (differs) {
        ++band;  // outside, mixing the face into the target: the feathered band
      } else if (std::equal(green.at(x, y), green.at(x, y) + 3, std::array<std::uint8_t, 3>{0, 255, 0}.begin())) {
        ++far;
        const std::uint8_t* p = magenta.at(x, y);
        far_unchanged += std::abs(p[0] - 255) + std::abs(p[1] - 0) + std::abs(p[2] - 255) <= 2;
      }
    }
  EXPECT_GT(inside, 2000u);
  EXPECT_GT(band, 100u);
  EXPECT_EQ(far_unchanged, far);
}

}  // namespace
}  // namespace lipmotion::face
