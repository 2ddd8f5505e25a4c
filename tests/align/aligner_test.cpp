// The refusal thresholds that Aligner::align applies, from the model's statistics and the options.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "align/aligner.hpp"
#include "core/error.hpp"

namespace lipmotion::align {
namespace {

Aligner aligner_with(const ScoreStatistics& right, const ScoreStatistics& wrong) {
  AcousticModel model =
      AcousticModel::prototype(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.5, 1, 2), Eigen::Vector3d::Constant(0.005));
  model.feature_config = "TARGETRATE = 100000.0\n";
  model.local_mismatches = right;
  model.wrong_local_mismatches = wrong;
  return Aligner(std::move(model));
}

TEST(AlignerThresholds, TheLocalCheckLeavesRoomBelowTheWrongTranscripts) {
  const ScoreStatistics right{3.0, 1.5, 0.5, 7.0, 40};
  // Wrong transcripts far above the right ones: refused only from 2 deviations below their mean.
  EXPECT_DOUBLE_EQ(aligner_with(right, {19.0, 4.0, 11.0, 29.0, 40}).local_mismatch_threshold({}), 11.0);
  AlignOptions options;
  options.wrong_local_mismatch_deviations = 3.0;
  EXPECT_DOUBLE_EQ(aligner_with(right, {19.0, 4.0, 11.0, 29.0, 40}).local_mismatch_threshold(options), 8.0);
  // Overlapping ones (a model from few clips): the right transcripts' mean + 2 deviations rules.
  const ScoreStatistics spread_right{4.0, 2.5, 0.5, 9.0, 40};
  EXPECT_DOUBLE_EQ(aligner_with(spread_right, {14.0, 4.0, 5.0, 26.0, 40}).local_mismatch_threshold({}), 9.0);
  // No figures of wrong transcripts (older files, large corpora): the right ones' rule and its floor.
  EXPECT_DOUBLE_EQ(aligner_with(right, {}).local_mismatch_threshold({}), 8.0);
  EXPECT_DOUBLE_EQ(aligner_with(spread_right, {}).local_mismatch_threshold({}), 9.0);
  // No local figures at all: no local check.
  EXPECT_EQ(aligner_with({}, {}).local_mismatch_threshold({}), std::numeric_limits<double>::infinity());
}

TEST(AlignerThresholds, AbsurdDeviationsAreRefused) {
  AlignOptions options;
  options.wrong_local_mismatch_deviations = -1.0;
  EXPECT_THROW(options.validate(), UsageError);
  options.wrong_local_mismatch_deviations = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(options.validate(), UsageError);
  options.wrong_local_mismatch_deviations = 0.0;
  EXPECT_NO_THROW(options.validate());
}

}  // namespace
}  // namespace lipmotion::align
