#include "audio/feature_csv.hpp"

#include <sstream>

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::audio {
namespace {

TEST(FeatureCsv, HeaderThenOneRowPerFrameWithItsStartTime) {
  FeatureMatrix features(3, 2);
  features << 1.5, -2.0, 0.125, 1e-8, 123456.789, 0.0;
  std::ostringstream out;
  write_feature_csv(out, features, {"c1", "c0"}, 0.01);
  EXPECT_EQ(out.str(), "t,c1,c0\n0.000,1.5,-2\n0.010,0.125,1e-08\n0.020,123456.8,0\n");
}

TEST(FeatureCsv, FinerFramePeriodsKeepMicroseconds) {
  std::ostringstream out;
  write_feature_csv(out, FeatureMatrix::Zero(2, 1), {"c1"}, 0.0025);
  EXPECT_EQ(out.str(), "t,c1\n0.000000,0\n0.002500,0\n");
}

TEST(FeatureCsv, ColumnNamesMustMatch) {
  std::ostringstream out;
  EXPECT_THROW(write_feature_csv(out, FeatureMatrix::Zero(2, 3), {"c1"}, 0.01), Error);
}

}  // namespace
}  // namespace lipmotion::audio
