#include "core/frame_rate.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion {
namespace {

TEST(FrameRate, ParsesIntegersRationalsAndNtscDecimals) {
  EXPECT_EQ(FrameRate::parse("25"), (FrameRate{25, 1}));
  const FrameRate ntsc = FrameRate::parse("30000/1001");
  EXPECT_EQ(ntsc.num, 30000);
  EXPECT_EQ(ntsc.den, 1001);
  EXPECT_EQ(FrameRate::parse("29.97"), ntsc);
  EXPECT_EQ(FrameRate::parse("23.976"), (FrameRate{24000, 1001}));
  EXPECT_EQ(FrameRate::parse("12.5"), (FrameRate{25, 2}));
  EXPECT_EQ(FrameRate::parse("50/2").to_string(), "25");
  EXPECT_EQ(ntsc.to_string(), "30000/1001");
}

TEST(FrameRate, RejectsNonsense) {
  for (const char* bad : {"", "0", "-25", "abc", "25/0", "1/0", "nan", "1e9", "25fps"})
    EXPECT_THROW(FrameRate::parse(bad), UsageError) << bad;
}

TEST(FrameRate, FrameTimesAreExactOverLongSpans) {
  const FrameRate ntsc{30000, 1001};
  EXPECT_DOUBLE_EQ(ntsc.frame_time(30000), 1001.0);
  EXPECT_EQ(ntsc.frame_at(ntsc.frame_time(123456)), 123456);
  EXPECT_EQ((FrameRate{25, 1}).frames_in(3.0), 75);
  EXPECT_EQ((FrameRate{25, 1}).frames_in(3.01), 76);
}

}  // namespace
}  // namespace lipmotion
