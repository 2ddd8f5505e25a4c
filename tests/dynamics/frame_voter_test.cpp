#include "dynamics/frame_voter.hpp"

#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "phonetics/frame_labels.hpp"

namespace lipmotion::dynamics {
namespace {

// Random alignments with gaps, boundaries on frame midpoints (ties) and very short phones.
std::vector<phonetics::PhoneInterval> random_intervals(std::mt19937_64& rng, double fps) {
  std::uniform_real_distribution<double> length(0.001, 0.2), gap(0.0, 1.0);
  std::uniform_int_distribution<int> phone(0, 40), kind(0, 9);
  std::vector<phonetics::PhoneInterval> intervals;
  double t = 0.0;
  while (t < 5.0) {
    double duration = length(rng);
    if (kind(rng) == 0) duration = (std::round(t * fps) + 0.5) / fps - t + 1.0 / fps;  // ends on a midpoint
    if (kind(rng) == 1) t += gap(rng) * 0.1;                                           // a gap before it
    intervals.push_back({static_cast<phonetics::PhoneId>(phone(rng)), t, t + duration});
    t += duration;
  }
  return intervals;
}

TEST(FrameVoter, GivesTheSameLabelsAsVotingOverTheWholeAlignment) {
  std::mt19937_64 rng(1);
  for (const FrameRate fps : {FrameRate{25, 1}, FrameRate{30000, 1001}}) {
    for (int trial = 0; trial < 50; ++trial) {
      const std::vector<phonetics::PhoneInterval> intervals = random_intervals(rng, fps.value());
      FrameVoter voter(fps);
      std::vector<phonetics::PhoneId> streamed;
      for (const phonetics::PhoneInterval& interval : intervals) {
        const std::size_t before = streamed.size();
        voter.add(interval, streamed);
        // Every frame that ends by this interval's end is out; none that goes on past it.
        EXPECT_LE(fps.frame_time(static_cast<std::int64_t>(streamed.size())), interval.end + 1e-12);
        EXPECT_GT(fps.frame_time(static_cast<std::int64_t>(streamed.size() + 1)), interval.end - 1e-12);
        EXPECT_GE(streamed.size(), before);
      }
      voter.finish(streamed);
      const std::vector<phonetics::PhoneId> whole =
          phonetics::label_frames(intervals, fps, phonetics::frame_count_for(intervals.back().end, fps));
      ASSERT_EQ(streamed, whole) << "trial " << trial;
    }
  }
}

TEST(FrameVoter, RejectsOverlappingAndEmptyIntervals) {
  FrameVoter voter(FrameRate{25, 1});
  std::vector<phonetics::PhoneId> out;
  voter.add({phonetics::kSilence, 0.0, 0.5}, out);
  EXPECT_THROW(voter.add({phonetics::kSilence, 0.4, 0.6}, out), Error);
  EXPECT_THROW(voter.add({phonetics::kSilence, 0.7, 0.7}, out), Error);
}

}  // namespace
}  // namespace lipmotion::dynamics
