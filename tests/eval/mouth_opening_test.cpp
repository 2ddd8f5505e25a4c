#include "eval/mouth_opening.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/aam_model.hpp"
#include "phonetics/phone_set.hpp"
#include "support/test_support.hpp"

namespace lipmotion::eval {
namespace {

const face::AamModel& shipped_face() {
  static const face::AamModel model = face::AamModel::load(testing::shipped_model_file("face.aam"));
  return model;
}

TEST(MouthOpening, IsTheMeanOpeningOverEachKindOfFrame) {
  const exports::FaceGeometry face(shipped_face());
  const Eigen::Index d = shipped_face().parameter_count();
  // Two faces: the mean, and one with the first mode at +2 (its mouth more or less open).
  Eigen::VectorXd mean_face = Eigen::VectorXd::Zero(d), other = mean_face;
  other(0) = 2.0 * std::sqrt(shipped_face().combined_variances(0));
  const double mean_opening = face.measures(mean_face).opening, other_opening = face.measures(other).opening;
  ASSERT_NE(mean_opening, other_opening);
  const std::vector<std::string> names = {"SIL", "AA", "AA", "B", "S", "AY", "M", "SIL"};
  std::vector<phonetics::PhoneId> phones;
  for (const auto& name : names) phones.push_back(phonetics::parse_phone(name));
  FeatureMatrix features(static_cast<Eigen::Index>(names.size()), d);
  for (Eigen::Index t = 0; t < features.rows(); ++t) features.row(t) = (t % 2 == 0 ? mean_face : other).transpose();
  const std::vector<FeatureMatrix> tracks = {features};
  const std::vector<std::vector<phonetics::PhoneId>> labels = {phones};
  const MouthOpening m = mouth_opening(face, tracks, labels);
  // Open vowels: frames 1 (other), 2 (mean), 5 (other); bilabials 3 (other), 6 (mean); silence 0, 7.
  EXPECT_EQ(m.frames, (std::array<std::size_t, 3>{3, 2, 2}));
  EXPECT_NEAR(m.of(MouthFrame::open_vowel), (2 * other_opening + mean_opening) / 3, 1e-12);
  EXPECT_NEAR(m.of(MouthFrame::bilabial), (other_opening + mean_opening) / 2, 1e-12);
  EXPECT_NEAR(m.of(MouthFrame::silence), (mean_opening + other_opening) / 2, 1e-12);
}

TEST(MouthOpening, AKindWithoutFramesIsNaNAndMismatchedInputIsAnError) {
  const exports::FaceGeometry face(shipped_face());
  const Eigen::Index d = shipped_face().parameter_count();
  const std::vector<FeatureMatrix> tracks = {FeatureMatrix::Zero(2, d)};
  const std::vector<std::vector<phonetics::PhoneId>> labels = {
      {phonetics::parse_phone("S"), phonetics::parse_phone("T")}};
  const MouthOpening m = mouth_opening(face, tracks, labels);
  for (const MouthFrame kind : kMouthFrames) EXPECT_TRUE(std::isnan(m.of(kind)));
  const std::vector<std::vector<phonetics::PhoneId>> short_labels = {{phonetics::parse_phone("S")}};
  EXPECT_THROW(mouth_opening(face, tracks, short_labels), Error);
  EXPECT_THROW(mouth_opening(face, tracks, {}), Error);
}

}  // namespace
}  // namespace lipmotion::eval
