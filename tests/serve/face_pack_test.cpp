#include "serve/face_pack.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/aam_model.hpp"
#include "support/test_support.hpp"

namespace lipmotion::serve {
namespace {

// What the page computes from the pack is the model's own face: the mesh where the model places
// it on its mean frame, the colours of its texture under its typical lighting.
TEST(FacePack, DecodesToTheModelsShapeAndTexture) {
  const face::AamModel model = face::AamModel::load(testing::shipped_model_file("face.aam"));
  const std::string pack = make_face_pack(model);
  Eigen::VectorXd combined = Eigen::VectorXd::Zero(model.parameter_count());
  for (Eigen::Index k = 0; k < combined.size(); ++k)
    combined[k] = 2.0 * std::sqrt(model.combined_variances[k]) * (k % 2 == 0 ? 1.0 : -1.0);
  const DecodedFace decoded = decode_face_pack(pack, combined);

  const face::Points expected = model.image_points(model.shape_params_of(combined), model.mean_frame_pose);
  ASSERT_EQ(decoded.points.size(), static_cast<std::size_t>(expected.size()));
  for (Eigen::Index k = 0; k < expected.rows(); ++k) {
    EXPECT_NEAR(decoded.points[2 * k], expected(k, 0), 1e-3);
    EXPECT_NEAR(decoded.points[2 * k + 1], expected(k, 1), 1e-3);
  }
  std::vector<float> texture(static_cast<std::size_t>(model.texture_size()));
  model.texture_of(combined, texture.data());
  ASSERT_EQ(decoded.texture.size(), texture.size());
  double worst = 0;
  for (std::size_t k = 0; k < texture.size(); ++k)
    worst = std::max(worst, std::abs(decoded.texture[k] - (model.mean_gain * texture[k] + model.mean_bias)));
  EXPECT_LT(worst, 0.5);  // within half a grey level of 255 after the 16-bit quantisation
}

TEST(FacePack, RefusesWhatIsNotAPack) {
  EXPECT_THROW(decode_face_pack("nonsense", Eigen::VectorXd::Zero(32)), Error);
  std::string cut = make_face_pack(face::AamModel::load(testing::shipped_model_file("face.aam")));
  cut.resize(cut.size() / 2);
  EXPECT_THROW(decode_face_pack(cut, Eigen::VectorXd::Zero(32)), Error);
}

}  // namespace
}  // namespace lipmotion::serve
