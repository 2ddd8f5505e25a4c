// `lipmotion phones` and `lipmotion labels` on the embedded GRID sample, and how they fail.
#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::write_file;

// One error line naming `part` (usually the file), exit `code`, nothing on stdout.
void expect_one_error_line(const testing::CliResult& r, const std::string& part, int code) {
  EXPECT_TRUE(testing::is_one_error_line(r, part, code));
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(PhonesCommand, PrintsEveryVariantOfEveryWord) {
  const auto r = run_cli({"phones", "Read 2, bin!"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "read\tR EH D\nread\tR IY D\ntwo\tT UW\nbin\tB IH N\n");
}

TEST(PhonesCommand, ListsAllUnknownWordsWhenStrict) {
  const auto r = run_cli({"phones", "blorpz the zzxq", "--strict-lexicon"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "lipmotion: error: unknown words: blorpz, zzxq (add them with --lexicon FILE)\n");
}

TEST(PhonesCommand, GuessesUnknownWordsWithEspeak) {
  const auto r = run_cli({"phones", "the soonish"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "the\tDH AH\nthe\tDH IY\nsoonish\tS UW N IH SH\n");
  EXPECT_EQ(r.err,
            "lipmotion: warning: 'soonish' is in no lexicon: guessed as S UW N IH SH (a --lexicon FILE entry overrides "
            "it)\n");
}

using PhonesLexiconTest = testing::TempDirTest;

TEST_F(PhonesLexiconTest, ExtraWordsFromLexiconFiles) {
  write_file(temp("extra.dict"), "blorpz B L AO1 R P S\nzzxq Z IH K\n");
  const auto r = run_cli({"phones", "blorpz zzxq", "--lexicon", temp("extra.dict").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "blorpz\tB L AO R P S\nzzxq\tZ IH K\n");
  expect_one_error_line(run_cli({"phones", "hi", "--lexicon", temp("missing.dict").string()}),
                        temp("missing.dict").string() + ": no such file", 1);
  write_file(temp("bad.dict"), "hi HH AY\nho HH QQ\n");
  expect_one_error_line(run_cli({"phones", "hi", "--lexicon", temp("bad.dict").string()}),
                        "bad.dict: line 2: unknown phone", 1);
  expect_one_error_line(run_cli({"phones", "?!"}), "no words", 2);
}

class LabelsCommandTest : public testing::TempDirTest {
 protected:
  testing::CliResult labels(const fs::path& in, const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"labels", in.string(), "-o", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_cli(args);
  }
  // The command fails with one line naming `part` and leaves only the files that were there.
  void expect_failure(const fs::path& in, const fs::path& out, std::vector<std::string> extra, const std::string& part,
                      int code) {
    const auto before = testing::list_files(temp_dir());
    expect_one_error_line(labels(in, out, std::move(extra)), part, code);
    EXPECT_EQ(testing::list_files(temp_dir()), before) << "left files behind";
  }
};

TEST_F(LabelsCommandTest, ConvertsEveryEmbeddedGridAlignmentThroughEveryFormat) {
  for (const auto& entry : fs::directory_iterator(testing::sample_dir() / "align")) {
    const std::string stem = entry.path().stem().string();
    ASSERT_EQ(labels(entry.path(), temp(stem + ".json")).exit_code, 0) << stem;
    ASSERT_EQ(labels(temp(stem + ".json"), temp(stem + ".TextGrid")).exit_code, 0) << stem;
    ASSERT_EQ(labels(temp(stem + ".TextGrid"), temp(stem + "2.json")).exit_code, 0) << stem;
    EXPECT_EQ(file_contents(temp(stem + ".json")), file_contents(temp(stem + "2.json"))) << stem;
    ASSERT_EQ(labels(entry.path(), temp(stem + ".lab")).exit_code, 0) << stem;
  }
  // bbie9s: "0 15500 sil" ... "50000 74500 sil" in 1/25000 s.
  EXPECT_EQ(file_contents(temp("bbie9s.lab")), "0 6200000 SIL\n20000000 29800000 SIL\n");
  EXPECT_THAT(file_contents(temp("bbie9s.json")), HasSubstr("\"word\": \"bin\""));
}

TEST_F(LabelsCommandTest, LabelsFramesByVotingAtAnyRate) {
  const fs::path align = testing::sample_align("bbie9s");
  ASSERT_EQ(labels(align, temp("a.track.csv"), {"--fps", "25"}).exit_code, 0);
  const std::string track = file_contents(temp("a.track.csv"));
  EXPECT_THAT(track, ::testing::StartsWith("# fps=25\n# alignment=bbie9s.align\nframe,t,phone\n0,0.000000,SIL\n"));
  // 2.98 s at 25 fps: 75 frames. sil ends at 0.62 s, mid-frame 15: SIL; frame 16 lies in "bin".
  EXPECT_EQ(std::count(track.begin(), track.end(), '\n'), 3 + 75);
  EXPECT_THAT(track, HasSubstr("\n15,0.600000,SIL\n16,0.640000,-\n"));
  EXPECT_THAT(track, HasSubstr("\n74,2.960000,SIL\n"));

  ASSERT_EQ(labels(align, temp("b.frames.csv"), {"--fps", "30000/1001", "--frames", "100"}).exit_code, 0);
  const std::string ntsc = file_contents(temp("b.frames.csv"));
  EXPECT_EQ(std::count(ntsc.begin(), ntsc.end(), '\n'), 3 + 100);
  EXPECT_THAT(ntsc, HasSubstr("\n89,2.969633,SIL\n90,3.003000,-\n"));  // past the audio's end

  // Through a TextGrid with real phones.
  write_file(
      temp("p.TextGrid"),
      "File type = \"ooTextFile short\"\n\"TextGrid\"\n0\n0.1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n0.1\n2\n"
      "0\n0.05\n\"\"\n0.05\n0.1\n\"B\"\n");
  ASSERT_EQ(labels(temp("p.TextGrid"), temp("p.track.csv"), {"--fps", "25"}).exit_code, 0);
  EXPECT_THAT(file_contents(temp("p.track.csv")),
              HasSubstr("frame,t,phone\n0,0.000000,SIL\n1,0.040000,B\n2,0.080000,B\n"));
}

TEST_F(LabelsCommandTest, BadInputsGiveOneErrorAndLeaveNothing) {
  const fs::path out = temp("out.json");
  expect_failure(temp("missing.align"), out, {}, temp("missing.align").string() + ": no such file", 1);
  write_file(temp("empty.align"), "");
  expect_failure(temp("empty.align"), out, {}, "empty.align: empty file", 1);
  write_file(temp("cut.json"), "{\"words\": [], \"phones\": [{\"phone\": \"SIL\", \"st");
  expect_failure(temp("cut.json"), out, {}, "cut.json: line 1: not valid JSON", 1);
  write_file(temp("junk.lab"), std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  expect_failure(temp("junk.lab"), out, {}, "junk.lab: line 1: not UTF-8", 1);
  write_file(temp("wrong.json"), file_contents(testing::sample_align("bbie9s")));
  expect_failure(temp("wrong.json"), out, {}, "wrong.json: line 1: not valid JSON", 1);
  write_file(temp("wrong.TextGrid"), file_contents(testing::sample_align("bbie9s")));
  expect_failure(temp("wrong.TextGrid"), out, {}, "wrong.TextGrid: line 1: expected a quoted string", 1);
  write_file(temp("overlap.align"), "0 100 sil\n50 200 bin\n");
  expect_failure(temp("overlap.align"), out, {}, "overlap.align: line 2: interval starts at", 1);
}

TEST_F(LabelsCommandTest, AbsurdOptionsGiveOneErrorAndLeaveNothing) {
  const fs::path align = testing::sample_align("bbie9s");
  const fs::path track = temp("a.track.csv");
  expect_failure(align, track, {"--fps", "0"}, "invalid frame rate '0'", 2);
  expect_failure(align, track, {"--fps", "abc"}, "invalid frame rate 'abc'", 2);
  expect_failure(align, track, {"--fps", "-25"}, "invalid frame rate", 2);
  expect_failure(align, track, {}, "--fps is required", 2);
  expect_failure(align, track, {"--fps", "25", "--frames", "0"}, "--frames must be between", 2);
  expect_failure(align, track, {"--fps", "25", "--frames", "abc"}, "--frames", 2);
  expect_failure(align, temp("a.json"), {"--fps", "25"}, "apply only to", 2);
  expect_failure(align, temp("a.wav"), {}, "a.wav: unknown output format", 2);
  expect_failure(align, temp("a.align"), {}, "a.align: unknown output format", 2);
  expect_failure(align, temp("no/such/folder/a.json"), {}, "does not exist", 1);
  write_file(temp("long.json"),
             "{\"duration\": 9000000, \"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}]}");
  expect_failure(temp("long.json"), track, {"--fps", "25"}, "long.json: the alignment lasts", 1);
  write_file(temp("in.json"), file_contents(testing::sample_align("bbie9s")));
  ASSERT_EQ(labels(align, temp("in.json")).exit_code, 0);
  const std::string before = file_contents(temp("in.json"));
  expect_failure(temp("in.json"), temp("in.json"), {}, "in.json: output would overwrite an input", 2);
  EXPECT_EQ(file_contents(temp("in.json")), before);
}

}  // namespace
}  // namespace lipmotion
