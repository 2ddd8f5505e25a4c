// The pages say what the paper's participants were told and nothing about the methods, escape
// what they show, and the video ranges a browser asks for are resolved as RFC 7233 says.
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "survey/pages.hpp"
#include "survey/server.hpp"

namespace lipmotion::survey {
namespace {
using ::testing::HasSubstr;
using ::testing::Not;

TEST(Pages, StartPageGivesThePapersInstructions) {
  const std::string page = start_page(12, std::nullopt);
  EXPECT_THAT(page, HasSubstr("12 pairs"));
  EXPECT_THAT(page, HasSubstr("either <strong>real</strong> or <strong>artificial</strong>"));
  EXPECT_THAT(page, HasSubstr("I cannot decide"));
  EXPECT_THAT(page, HasSubstr("action=\"/start\""));
  EXPECT_THAT(page, Not(HasSubstr("Continue")));
  EXPECT_THAT(start_page(12, "/p/abc/4"), HasSubstr("href=\"/p/abc/4\""));
  // Offline: nothing fetched from elsewhere, no script.
  for (const std::string& p : {page, pair_page({"t", 1, 2, "/v/a", "/v/b", "video/mp4", "video/mp4"})}) {
    EXPECT_THAT(p, Not(HasSubstr("http")));
    EXPECT_THAT(p, Not(HasSubstr("<script")));
    EXPECT_THAT(p, Not(HasSubstr("<link")));
  }
}

TEST(Pages, PairPageHasTwoVideosThreeAnswersAndTheProgress) {
  const std::string page = pair_page({"0123", 3, 12, "/v/aaaa", "/v/bbbb", "video/mp4", "video/webm"});
  EXPECT_THAT(page, HasSubstr("<title>Pair 3 of 12</title>"));
  EXPECT_THAT(
      page,
      HasSubstr(
          "<video id=\"left\" controls preload=\"auto\" playsinline><source src=\"/v/aaaa\" type=\"video/mp4\">"));
  EXPECT_THAT(page, HasSubstr("<source src=\"/v/bbbb\" type=\"video/webm\">"));
  EXPECT_THAT(page, HasSubstr("action=\"/p/0123/3\""));
  for (const char* choice : {"left", "undecided", "right"})
    EXPECT_THAT(page, HasSubstr(std::string("name=\"choice\" value=\"") + choice + "\""));
}

TEST(Pages, EscapesMarkup) {
  const std::string page = message_page("<b>", "x < y", "/?a=1&b=2", "go");
  EXPECT_THAT(page, HasSubstr("href=\"/?a=1&amp;b=2\""));
  EXPECT_THAT(page, HasSubstr("<h1>&lt;b&gt;</h1>"));
  EXPECT_THAT(page, HasSubstr("<p>x &lt; y</p>"));
}

std::optional<ByteRange> resolve(std::vector<std::pair<std::int64_t, std::int64_t>> ranges, std::uintmax_t size) {
  return resolve_byte_range(ranges, size);
}

TEST(ByteRanges, FollowRfc7233) {
  const auto whole = resolve({}, 1000);
  ASSERT_TRUE(whole);
  EXPECT_FALSE(whole->partial);
  EXPECT_EQ(whole->length, 1000u);
  const auto middle = resolve({{100, 199}}, 1000);  // bytes=100-199
  ASSERT_TRUE(middle && middle->partial);
  EXPECT_EQ(middle->first, 100u);
  EXPECT_EQ(middle->length, 100u);
  const auto open = resolve({{990, -1}}, 1000);  // bytes=990-
  ASSERT_TRUE(open);
  EXPECT_EQ(open->first, 990u);
  EXPECT_EQ(open->length, 10u);
  const auto clamped = resolve({{10, 5000}}, 1000);
  ASSERT_TRUE(clamped);
  EXPECT_EQ(clamped->length, 990u);
  const auto suffix = resolve({{-1, 30}}, 1000);  // bytes=-30
  ASSERT_TRUE(suffix);
  EXPECT_EQ(suffix->first, 970u);
  EXPECT_EQ(suffix->length, 30u);
  const auto long_suffix = resolve({{-1, 3000}}, 1000);
  ASSERT_TRUE(long_suffix);
  EXPECT_EQ(long_suffix->first, 0u);
  EXPECT_EQ(long_suffix->length, 1000u);
  const auto several = resolve({{0, 1}, {5, 6}}, 1000);  // answered with the whole file
  ASSERT_TRUE(several);
  EXPECT_FALSE(several->partial);
  EXPECT_EQ(several->length, 1000u);
  EXPECT_FALSE(resolve({{1000, -1}}, 1000));  // starts past the end
  EXPECT_FALSE(resolve({{50, 10}}, 1000));    // backwards
  EXPECT_FALSE(resolve({{-1, 0}}, 1000));     // empty suffix
  EXPECT_FALSE(resolve({{0, 10}}, 0));        // an empty file has no bytes to give
}

TEST(ByteRanges, ParsedStrictlyFromTheHeader) {
  using Ranges = std::vector<std::pair<std::int64_t, std::int64_t>>;
  EXPECT_EQ(parse_byte_ranges("bytes=100-199"), Ranges({{100, 199}}));
  EXPECT_EQ(parse_byte_ranges("bytes=990-"), Ranges({{990, -1}}));
  EXPECT_EQ(parse_byte_ranges("bytes=-30"), Ranges({{-1, 30}}));
  EXPECT_EQ(parse_byte_ranges("bytes=0-1, 5-6,9-"), Ranges({{0, 1}, {5, 6}, {9, -1}}));
  for (const char* bad : {"", "bytes=", "bytes=-", "bytes=5", "bytes=9-3", "bytes=a-b", "bytes=1-2,", "items=0-1",
                          "bytes=+1-2", "bytes=0-99999999999999999999", "bytes=1 -2", "Bytes=0-1"})
    EXPECT_FALSE(parse_byte_ranges(bad)) << bad;
}

}  // namespace
}  // namespace lipmotion::survey
