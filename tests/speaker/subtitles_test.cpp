#include "speaker/subtitles.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::speaker {
namespace {

TEST(Subtitles, SubRipCuesWithMarkupAndSoundDescriptionsTakenOut) {
  const std::string srt =
      "\xEF\xBB\xBF"
      "1\r\n00:00:01,000 --> 00:00:03,500\r\n<i>Bin blue</i> at F\r\ntwo now.\r\n\r\n"
      "2\n00:00:04,250 --> 00:00:05,000\n[music]\n\n"
      "3\n01:02:03,004 --> 01:02:04,000 X1:10\n{\\an8}Tom &amp; Jerry (laughs)\n";
  const std::vector<Cue> cues = parse_srt(srt, "a.srt");
  ASSERT_EQ(cues.size(), 2u);  // the music-only cue has no words
  EXPECT_DOUBLE_EQ(cues[0].start, 1.0);
  EXPECT_DOUBLE_EQ(cues[0].end, 3.5);
  EXPECT_EQ(cues[0].text, "Bin blue at F two now.");
  EXPECT_NEAR(cues[1].start, 3723.004, 1e-9);
  EXPECT_EQ(cues[1].text, "Tom & Jerry");
}

TEST(Subtitles, WebVttWithHeaderNotesIdentifiersAndVoiceTags) {
  const std::string vtt =
      "WEBVTT - a talk\nKind: captions\n\nNOTE this is not a cue\n00:00:00.000 --> 00:00:01.000\n\n"
      "STYLE\n::cue { color: red }\n\n"
      "intro\n00:01.500 --> 00:03.000 align:start position:10%\n<v Ann>Place red</v> <c.loud>by G</c>\nnine soon\n";
  const std::vector<Cue> cues = parse_vtt(vtt, "a.vtt");
  ASSERT_EQ(cues.size(), 1u);
  EXPECT_DOUBLE_EQ(cues[0].start, 1.5);
  EXPECT_DOUBLE_EQ(cues[0].end, 3.0);
  EXPECT_EQ(cues[0].text, "Place red by G nine soon");
}

void expect_error(const std::string& text, bool vtt, const std::string& part) {
  try {
    vtt ? parse_vtt(text, "bad.sub") : parse_srt(text, "bad.sub");
    ADD_FAILURE() << "no error for: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "bad.sub");
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Subtitles, MalformedFilesAreErrorsNamingTheLine) {
  expect_error("1\n00:00:01,000 -> 00:00:02,000\nwords\n", false, "line 1: a cue without a timing line");
  expect_error("1\n00:00:03,000 --> 00:00:02,000\nwords\n", false, "line 2: the cue ends before it starts");
  expect_error("1\n00:00:xx,000 --> 00:00:02,000\nwords\n", false, "line 2: not a cue timing");
  expect_error("1\n00:00:61,000 --> 00:01:02,000\nwords\n", false, "not a cue timing");
  expect_error("1\n00:00:01 --> 00:00:02,000\nwords\n", false, "not a cue timing");
  expect_error("00:01.000 --> 00:02.000\nwords\n", true, "starts with WEBVTT");
  expect_error("WEBVTTX\n\n00:01.000 --> 00:02.000\nwords\n", true, "starts with WEBVTT");
  const std::string long_line(5000, 'x');
  try {
    parse_srt("1\n" + long_line + " --> 00:00:02,000\nwords\n", "bad.sub");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_LT(std::string(e.what()).size(), 200u) << "the error line quotes the input whole";
  }
}

TEST(Subtitles, EmptyAndBlankFilesHaveNoCues) {
  EXPECT_TRUE(parse_srt("", "a.srt").empty());
  EXPECT_TRUE(parse_srt("\n\n\r\n", "a.srt").empty());
  EXPECT_TRUE(parse_vtt("WEBVTT\n", "a.vtt").empty());
}

}  // namespace
}  // namespace lipmotion::speaker
