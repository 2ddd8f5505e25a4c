#include "phonetics/frame_labels.hpp"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::phonetics {
namespace {

using ::testing::ElementsAre;

const PhoneId A = parse_phone("AA");
const PhoneId B = parse_phone("B");
const PhoneId C = parse_phone("CH");

TEST(FrameCount, CountsFramesStartingBeforeTheEnd) {
  EXPECT_EQ(frame_count_for(2.98, {25, 1}), 75u);
  EXPECT_EQ(frame_count_for(3.0, {25, 1}), 75u);  // frame 75 would start exactly at the end
  EXPECT_EQ(frame_count_for(3.0001, {25, 1}), 76u);
  EXPECT_EQ(frame_count_for(1.0, {30000, 1001}), 30u);        // 29.97 frames start within a second
  EXPECT_EQ(frame_count_for(1001.0, {30000, 1001}), 30000u);  // exactly, despite rounding
  EXPECT_EQ(frame_count_for(0.0, {25, 1}), 0u);
  EXPECT_EQ(frame_count_for(0.1, {100, 1}), 10u);
  EXPECT_THROW(frame_count_for(1e300, {25, 1}), Error);
  EXPECT_THROW(frame_count_for(std::nan(""), {25, 1}), Error);
}

TEST(LabelFrames, TheLargestOverlapWins) {
  // 25 fps: frames [0,.04) [.04,.08) [.08,.12). A covers 0.01 of frame 1, B 0.03.
  const std::vector<PhoneInterval> phones{{A, 0.0, 0.05}, {B, 0.05, 0.1}};
  EXPECT_THAT(label_frames(phones, {25, 1}, 3), ElementsAre(A, B, B));
}

TEST(LabelFrames, ManyPhonesInOneFrame) {
  // Frame 0 of 25 fps: A 0.010, B 0.016, C 0.014.
  const std::vector<PhoneInterval> phones{{A, 0.0, 0.010}, {B, 0.010, 0.026}, {C, 0.026, 0.040}};
  EXPECT_THAT(label_frames(phones, {25, 1}, 1), ElementsAre(B));
}

TEST(LabelFrames, TiesGoToTheEarlierPhone) {
  // The boundary at each frame's midpoint: both phones cover exactly half.
  EXPECT_THAT(label_frames({{A, 0.0, 0.02}, {B, 0.02, 0.06}, {C, 0.06, 0.08}}, {25, 1}, 2), ElementsAre(A, B));
  // Three equal thirds of a 100 fps frame, and an exact tie that is inexact in binary.
  EXPECT_THAT(label_frames({{C, 0.0, 0.01 / 3}, {A, 0.01 / 3, 0.02 / 3}, {B, 0.02 / 3, 0.01}}, {100, 1}, 1),
              ElementsAre(C));
  EXPECT_THAT(label_frames({{B, 0.0, 0.3 + 0.05}, {A, 0.35, 0.4}}, {10, 1}, 4), ElementsAre(B, B, B, B));
}

TEST(LabelFrames, UncoveredTimeDoesNotVote) {
  // Frame 1 [.04,.08): A covers 0.005 of it, the rest is a gap: A. Frame 2: only gap: "-".
  // Frame 3 [.12,.16): B from .155. Frame 4 beyond the alignment.
  const std::vector<PhoneInterval> phones{{A, 0.0, 0.045}, {B, 0.155, 0.16}};
  EXPECT_THAT(label_frames(phones, {25, 1}, 5), ElementsAre(A, A, kNoPhone, B, kNoPhone));
  EXPECT_THAT(label_frames({}, {25, 1}, 2), ElementsAre(kNoPhone, kNoPhone));
}

TEST(LabelFrames, NtscOverAnHourDoesNotDrift) {
  // Phones change exactly at frame starts k * 1001/30000 s (k multiple of 7), shifted slightly
  // left or right of the start: each frame must still take the phone that starts in it or
  // just before it.
  const FrameRate ntsc{30000, 1001};
  const std::size_t frames = 108000;  // one hour
  std::vector<PhoneInterval> phones;
  for (std::size_t k = 0; k < frames; k += 7) {
    const double start = ntsc.frame_time(static_cast<std::int64_t>(k)) + (k % 2 == 0 ? 1e-4 : -1e-4);
    if (!phones.empty()) phones.back().end = start;
    phones.push_back({static_cast<PhoneId>((k / 7) % 3), std::max(start, 0.0), 0.0});
  }
  phones.back().end = ntsc.frame_time(static_cast<std::int64_t>(frames));
  const auto labels = label_frames(phones, ntsc, frames);
  for (std::size_t k = 0; k < frames; ++k) ASSERT_EQ(labels[k], static_cast<PhoneId>((k / 7) % 3)) << "frame " << k;
}

TEST(LabelFrames, AnAlignmentsFramesAreThoseStartingWithinItsDuration) {
  Alignment alignment;
  alignment.duration = 0.1;
  alignment.phones = {{A, 0.0, 0.05}, {B, 0.05, 0.1}};
  EXPECT_THAT(label_frames(alignment, {25, 1}), ElementsAre(A, B, B));
}

TEST(LabelFrames, AtOneHundredFramesPerSecond) {
  const std::vector<PhoneInterval> phones{{A, 0.0, 0.024}, {B, 0.024, 0.031}, {C, 0.031, 0.05}};
  // [0,.01) A; [.01,.02) A; [.02,.03): A .004 / B .006; [.03,.04): B .001 / C .009; [.04,.05) C.
  EXPECT_THAT(label_frames(phones, {100, 1}, 5), ElementsAre(A, A, B, C, C));
}

}  // namespace
}  // namespace lipmotion::phonetics
