#include "align/features.hpp"

#include <gtest/gtest.h>

#include "audio/mfcc_options.hpp"
#include "core/error.hpp"

namespace lipmotion::align {
namespace {

// A model keeps its feature extraction as HTK configuration text; reading it back must give the
// same analysis, or alignment would compute other features than training did.
TEST(FeatureConfig, RoundTripsEveryOptionTheModelKeeps) {
  audio::MfccOptions options = default_feature_options(true);
  options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A_Z");
  options.num_chans = 24;
  options.preemphasis = 0.95;
  options.normalise_energy = true;
  options.add_dither = 2.5;
  const audio::MfccOptions back = parse_htk_config(to_htk_config(options));
  EXPECT_EQ(back.target_kind.to_string(), "MFCC_E_D_A_Z");
  EXPECT_EQ(back.num_chans, 24);
  EXPECT_EQ(back.preemphasis, 0.95);
  EXPECT_TRUE(back.normalise_energy);
  EXPECT_EQ(back.add_dither, 2.5);
  EXPECT_EQ(to_htk_config(back), to_htk_config(options));
}

TEST(FeatureConfig, WithoutDitherTheTextIsAsBefore) {
  // Models trained before ADDDITHER existed keep reading (and writing) the same configuration.
  const std::string text = to_htk_config(default_feature_options(true));
  EXPECT_EQ(text.find("ADDDITHER"), std::string::npos);
  EXPECT_EQ(parse_htk_config(text).add_dither, 0.0);
}

TEST(FeatureConfig, BadLinesAreUsageErrors) {
  EXPECT_THROW(parse_htk_config("TARGETKIND MFCC_0"), UsageError);
  EXPECT_THROW(parse_htk_config("NOSUCHVARIABLE = 3"), UsageError);
  EXPECT_THROW(parse_htk_config("ADDDITHER = -1"), UsageError);
}

}  // namespace
}  // namespace lipmotion::align
