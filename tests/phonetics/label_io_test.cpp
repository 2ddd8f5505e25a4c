#include "phonetics/label_io.hpp"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion::phonetics {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const PhoneId SIL = kSilence;
const PhoneId B = parse_phone("B");
const PhoneId IH = parse_phone("IH");
const PhoneId N = parse_phone("N");
const PhoneId UW = parse_phone("UW");
const PhoneId L = parse_phone("L");

// "bin blue" between silences; times are whole multiples of HTK's 100 ns.
Alignment sample_alignment() {
  Alignment a;
  a.audio = "clip \"one\".wav";
  a.duration = 1.5;
  a.score = -61.25;
  a.transcript_fit = Alignment::TranscriptFit{0.5, 1.25, 6.5, 8.0};
  const std::vector<PhoneInterval> bin{{B, 0.3, 0.35}, {IH, 0.35, 0.4211}, {N, 0.4211, 0.5}};
  const std::vector<PhoneInterval> blue{{B, 0.5, 0.55}, {L, 0.55, 0.6}, {UW, 0.6, 0.8}};
  a.words = {{"bin", 0.3, 0.5, bin}, {"blue", 0.5, 0.8, blue}};
  a.phones.push_back({SIL, 0.0, 0.3});
  a.phones.insert(a.phones.end(), bin.begin(), bin.end());
  a.phones.insert(a.phones.end(), blue.begin(), blue.end());
  a.phones.push_back({SIL, 0.8, 1.5});
  return a;
}

void expect_same_phones(const std::vector<PhoneInterval>& a, const std::vector<PhoneInterval>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].phone, b[i].phone) << i;
    EXPECT_EQ(a[i].start, b[i].start) << i;
    EXPECT_EQ(a[i].end, b[i].end) << i;
  }
}

void expect_same_words(const std::vector<WordInterval>& a, const std::vector<WordInterval>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].word, b[i].word);
    EXPECT_EQ(a[i].start, b[i].start);
    EXPECT_EQ(a[i].end, b[i].end);
    expect_same_phones(a[i].phones, b[i].phones);
  }
}

class LabelIoTest : public testing::TempDirTest {
 protected:
  fs::path write(const std::string& name, const std::string& content) {
    write_text_atomically(temp(name), content);
    return temp(name);
  }
  // Reading `content` as `name` fails with an error naming the file and containing `part`.
  void expect_error(const std::string& name, const std::string& content, const std::string& part) {
    const fs::path file = write(name, content);
    try {
      read_alignment(file);
      ADD_FAILURE() << "no error for " << name << ": " << content;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ": "));
      EXPECT_THAT(e.what(), HasSubstr(part)) << name;
    }
  }
};

TEST_F(LabelIoTest, JsonRoundTripIsExact) {
  const Alignment a = sample_alignment();
  write_alignment(temp("a.json"), a);
  const Alignment b = read_alignment(temp("a.json"));
  EXPECT_EQ(b.audio, a.audio);
  EXPECT_EQ(b.duration, a.duration);
  EXPECT_EQ(b.score, a.score);
  ASSERT_TRUE(b.transcript_fit);
  EXPECT_EQ(b.transcript_fit->mismatch, 0.5);
  EXPECT_EQ(b.transcript_fit->mismatch_limit, 1.25);
  EXPECT_EQ(b.transcript_fit->local_mismatch, 6.5);
  EXPECT_EQ(b.transcript_fit->local_mismatch_limit, 8.0);
  EXPECT_DOUBLE_EQ(b.transcript_fit->share_of_limit(), 6.5 / 8.0);
  expect_same_words(b.words, a.words);
  expect_same_phones(b.phones, a.phones);
}

TEST_F(LabelIoTest, JsonTranscriptFitWithoutALocalCheckRoundTrips) {
  Alignment a = sample_alignment();
  a.transcript_fit->local_mismatch_limit = std::numeric_limits<double>::infinity();
  write_alignment(temp("a.json"), a);
  EXPECT_THAT(lipmotion::testing::file_contents(temp("a.json")), HasSubstr("\"local_mismatch_limit\": null"));
  const Alignment b = read_alignment(temp("a.json"));
  ASSERT_TRUE(b.transcript_fit);
  EXPECT_TRUE(std::isinf(b.transcript_fit->local_mismatch_limit));
  EXPECT_DOUBLE_EQ(b.transcript_fit->share_of_limit(), 0.5 / 1.25);  // the whole file's figure alone
  a.transcript_fit.reset();
  write_alignment(temp("none.json"), a);
  EXPECT_FALSE(read_alignment(temp("none.json")).transcript_fit);
}

TEST_F(LabelIoTest, TextGridRoundTripKeepsWordsAndPhones) {
  const Alignment a = sample_alignment();
  write_alignment(temp("a.TextGrid"), a);
  const Alignment b = read_alignment(temp("a.TextGrid"));
  EXPECT_EQ(b.duration, a.duration);
  expect_same_words(b.words, a.words);
  expect_same_phones(b.phones, a.phones);
}

TEST_F(LabelIoTest, HtkLabRoundTripKeepsThePhones) {
  const Alignment a = sample_alignment();
  write_alignment(temp("a.lab"), a);
  EXPECT_THAT(read_file(temp("a.lab")),
              ::testing::StartsWith("0 3000000 SIL\n3000000 3500000 B\n3500000 4211000 IH\n"));
  const Alignment b = read_alignment(temp("a.lab"));
  expect_same_phones(b.phones, a.phones);
  EXPECT_TRUE(b.words.empty());
  EXPECT_EQ(b.duration, 1.5);
}

TEST_F(LabelIoTest, HtkLabWordLabelsAsHViteWritesThem) {
  const Alignment a =
      read_alignment(write("w.lab",
                           "0 3000000 sil -50.5 sil -50.5\n"
                           "3000000 3500000 b -10 bin -30\n3500000 4000000 ih -10\n4000000 5000000 n -10\n"
                           "5000000 5200000 sp -1\n"
                           "5200000 5500000 b blue\n5500000 6000000 l\n6000000 8000000 uw\n"
                           "8000000 15000000 sil -3 sil\n"));
  ASSERT_EQ(a.words.size(), 2u);
  EXPECT_EQ(a.words[0].word, "bin");
  EXPECT_EQ(a.words[0].start, 0.3);
  EXPECT_EQ(a.words[0].end, 0.5);  // the short pause after it is silence, not part of the word
  EXPECT_EQ(a.words[0].phones.size(), 3u);
  EXPECT_EQ(a.words[1].word, "blue");
  EXPECT_EQ(a.words[1].start, 0.52);
  EXPECT_EQ(a.words[1].end, 0.8);
  EXPECT_EQ(a.phones.size(), 9u);
  EXPECT_EQ(a.phones[4].phone, kSilence);
}

TEST_F(LabelIoTest, GapsSurviveTextGridAndLab) {
  Alignment a;
  a.duration = 2.0;
  a.phones = {{SIL, 0.0, 0.5}, {SIL, 1.0, 2.0}};
  a.words = {{"bin", 0.5, 1.0, {}}};
  for (const char* name : {"g.TextGrid", "g.lab", "g.json"}) {
    write_alignment(temp(name), a);
    const Alignment b = read_alignment(temp(name));
    expect_same_phones(b.phones, a.phones);
    EXPECT_EQ(b.duration, 2.0) << name;
  }
}

TEST_F(LabelIoTest, ReadsEveryEmbeddedGridAlignFile) {
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(testing::sample_dir() / "align")) {
    const Alignment a = read_alignment(entry.path());
    ++files;
    EXPECT_EQ(a.words.size(), 6u) << entry.path();  // GRID: command colour preposition letter digit adverb
    EXPECT_NEAR(a.duration, 3.0, 0.05);
    ASSERT_FALSE(a.phones.empty());
    EXPECT_EQ(a.phones.front().start, 0.0);
    for (const PhoneInterval& p : a.phones) EXPECT_EQ(p.phone, kSilence);
    for (const WordInterval& w : a.words) {
      EXPECT_TRUE(w.phones.empty());
      EXPECT_NE(w.word, "sil");
      EXPECT_NE(w.word, "sp");
    }
  }
  EXPECT_EQ(files, 30u);
}

TEST_F(LabelIoTest, ReadsEveryGridAlignFileOfTheSharedCorpus) {
  const fs::path corpus = testing::shared_corpus_dir();
  if (corpus.empty()) GTEST_SKIP() << "../shared is absent";
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(corpus / "align")) {
    EXPECT_EQ(read_alignment(entry.path()).words.size(), 6u) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 400u);
}

TEST_F(LabelIoTest, GridAlignUnitsAreOneTwentyFiveThousandthSeconds) {
  const Alignment a =
      read_alignment(write("x.align", "0 15500 sil\n15500 21500 bin\n21500 22000 sp\n22000 74500 sil\n"));
  ASSERT_EQ(a.words.size(), 1u);
  EXPECT_EQ(a.words[0].start, 0.62);
  EXPECT_EQ(a.words[0].end, 0.86);
  EXPECT_EQ(a.phones.size(), 3u);
  EXPECT_EQ(a.duration, 2.98);
}

TEST_F(LabelIoTest, ReadsTheShortTextGridFormWithEmptyPhonesAsSilence) {
  const fs::path file =
      write("s.TextGrid",
            "File type = \"ooTextFile short\"\n\"TextGrid\"\n\n0\n1\n<exists>\n2\n"
            "\"IntervalTier\"\n\"phones\"\n0\n1\n3\n0\n0.25\n\"\"\n0.25\n0.5\n\"b\"\n0.5\n1\n\"ih1\"\n"
            "\"IntervalTier\"\n\"words\"\n0\n1\n2\n0\n0.25\n\"sil\"\n0.25\n1\n\"Bi\"\"n\"\n");
  const Alignment a = read_alignment(file);
  expect_same_phones(a.phones, {{SIL, 0.0, 0.25}, {B, 0.25, 0.5}, {IH, 0.5, 1.0}});
  ASSERT_EQ(a.words.size(), 1u);
  EXPECT_EQ(a.words[0].word, "Bi\"n");
  EXPECT_EQ(a.words[0].phones.size(), 2u);
  EXPECT_EQ(a.duration, 1.0);
}

TEST_F(LabelIoTest, ReadsUtf16TextGridsAsPraatWritesThem) {
  write_alignment(temp("u8.TextGrid"), sample_alignment());
  const std::string utf8 = read_file(temp("u8.TextGrid"));
  std::string utf16 = "\xFF\xFE";
  for (const char c : utf8) {
    utf16 += c;
    utf16 += '\0';
  }
  const Alignment a = read_alignment(write("u16.TextGrid", utf16));
  expect_same_phones(a.phones, sample_alignment().phones);
}

TEST_F(LabelIoTest, WritesOnlyWritableFormats) {
  EXPECT_THROW(write_alignment(temp("a.align"), sample_alignment()), UsageError);
  EXPECT_THROW(write_alignment(temp("a.txt"), sample_alignment()), UsageError);
  EXPECT_TRUE(testing::list_files(temp_dir()).empty());
}

TEST_F(LabelIoTest, StrictErrorsForHtkLab) {
  expect_error("a.lab", "0 100 SIL\n50 200 B\n", "line 2: interval starts at");
  expect_error("a.lab", "100 200 SIL\n0 100 B\n", "line 2: interval starts at");
  expect_error("a.lab", "-100 200 SIL\n", "line 1: negative start time");
  expect_error("a.lab", "0 100 SIL\n200 150 B\n", "line 2: interval ends");
  expect_error("a.lab", "0 100 SIL\n100 200 QQ\n", "line 2: unknown phone label 'QQ'");
  expect_error("a.lab", "0 100 SIL\n100 2", "line 2: expected 'start end PHONE [score] [WORD [score]]'");
  expect_error("a.lab", "SIL\nB\n", "line 1: a label without times");
  expect_error("a.lab", "0.5 1.0 SIL\n", "line 1: times must be integers");
  expect_error("a.lab", "0 100 SIL -1.5 sil 2 extra\n", "line 1: expected 'start end PHONE [score] [WORD [score]]'");
  expect_error("a.lab", "{\"phones\": []}\n", "line 1:");
  expect_error("a.lab", "0 100 S\xC3IL\n", "line 1: not UTF-8 text");
  expect_error("a.lab", std::string("0 100 SIL\n\0\0\0", 13), "line 2: binary data");
  expect_error("a.lab", "", "empty file");
  expect_error("a.lab", "\n  \n", "empty file");
}

TEST_F(LabelIoTest, StrictErrorsForGridAlign) {
  expect_error("a.align", "0 100 sil\n50 200 bin\n", "line 2: interval starts at");
  expect_error("a.align", "0 100 sil\n100 200\n", "line 2: expected 'start end word'");
  expect_error("a.align", "0 x sil\n", "line 1: times must be integers");
  expect_error("a.align", "0 100 sil\n100 100 bin\n", "line 2: interval ends");
}

TEST_F(LabelIoTest, StrictErrorsForJson) {
  expect_error("a.json", "{\"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}],\n \"words\": [",
               "line 2: not valid JSON");
  expect_error("a.json", "0 100 SIL\n", "not valid JSON");
  // A number too large for a double is refused by the parser itself, as invalid JSON.
  expect_error("a.json", "{\"duration\": 1" + std::string(2000, '0') + ", \"words\": [], \"phones\": []}",
               "not valid JSON");
  expect_error("a.json", "[1, 2]", "expected a JSON object");
  expect_error("a.json", "{\"words\": []}", "missing \"phones\"");
  expect_error("a.json", "{\"words\": [], \"phones\": [{\"phone\": \"QQ\", \"start\": 0, \"end\": 1}]}",
               "phones[0]: unknown phone label 'QQ'");
  expect_error("a.json", "{\"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": \"0\", \"end\": 1}]}",
               "phones[0].start: expected a number");
  expect_error("a.json",
               "{\"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}, "
               "{\"phone\": \"B\", \"start\": 0.5, \"end\": 2}]}",
               "phones[1]: interval starts at 0.5");
  expect_error("a.json",
               "{\"words\": [{\"word\": \"b\", \"start\": 0, \"end\": 0.5, \"phones\": "
               "[{\"phone\": \"B\", \"start\": 0.4, \"end\": 0.7}]}], \"phones\": [{\"phone\": \"B\", \"start\": 0, "
               "\"end\": 1}]}",
               "words[0].phones[0]: phone lies outside its word");
  expect_error("a.json",
               "{\"duration\": 0.5, \"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}]}",
               "duration 0.5 is shorter");
  expect_error("a.json", "{\"words\": [], \"phones\": []}", "no intervals");
  const std::string phones = "\"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}]";
  expect_error("a.json", "{" + phones + ", \"transcript_fit\": 3}", "transcript_fit: expected an object");
  expect_error("a.json", "{" + phones + ", \"transcript_fit\": {\"mismatch\": 1}}",
               "transcript_fit: missing \"mismatch_limit\"");
  expect_error("a.json",
               "{" + phones +
                   ", \"transcript_fit\": {\"mismatch\": 1, \"mismatch_limit\": 0, \"local_mismatch\": 2, "
                   "\"local_mismatch_limit\": 8}}",
               "the limits must be positive");
  expect_error("a.json",
               "{\"duration\": 1e300, \"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1}]}",
               "duration 1e+300 s is beyond any recording");
  expect_error("a.json", "{\"words\": [], \"phones\": [{\"phone\": \"SIL\", \"start\": 0, \"end\": 1e12}]}",
               "phones[0]: time 1000000000000 s is beyond any recording");
}

TEST_F(LabelIoTest, StrictErrorsForTextGrid) {
  write_alignment(temp("good.TextGrid"), sample_alignment());
  const std::string good = read_file(temp("good.TextGrid"));
  expect_error("a.TextGrid", good.substr(0, good.rfind('\n', good.size() / 2) + 1), "truncated TextGrid");
  expect_error("a.TextGrid", good.substr(0, good.rfind('"') - 1), "unterminated string");
  std::string renamed = good;
  renamed.replace(renamed.find("\"phones\""), 8, "\"phonemes\"");
  expect_error("a.TextGrid", renamed, "no interval tier named \"phones\"");
  std::string bad_phone = good;
  bad_phone.replace(bad_phone.find("text = \"IH\""), 11, "text = \"QQ\"");
  expect_error("a.TextGrid", bad_phone, "unknown phone label 'QQ'");
  expect_error("a.TextGrid", "File type = \"ooTextFile\"\nObject class = \"Pitch 1\"\n", "not a TextGrid");
  expect_error("a.TextGrid", "0 100 SIL\n", "expected a quoted string");
  std::string overlap = good;
  overlap.replace(overlap.find("xmin = 0.35"), 11, "xmin = 0.33");
  expect_error("a.TextGrid", overlap, "interval starts at 0.33");
  expect_error("a.TextGrid", good + "\"extra\"\n", "unexpected content after the last tier");
  std::string backwards = good;
  backwards.replace(backwards.find("xmax = 1.5"), 10, "xmax = -1");
  expect_error("a.TextGrid", backwards, "are not a time span");
  // A stray byte is named by its value, and a long quoted value is cut: one short printable line.
  expect_error("a.TextGrid", good.substr(0, good.find("xmin")) + "\x01" + good.substr(good.find("xmin")),
               "unexpected byte 0x01");
  // A count beyond anything the file could hold (and beyond size_t) is refused before it is used.
  std::string huge_count = good;
  huge_count.replace(huge_count.find("size = "), 8, "size = 2e100 ");
  expect_error("a.TextGrid", huge_count, "the number of tiers must be a whole number");
  std::string long_class = good;
  long_class.replace(long_class.find("\"IntervalTier\""), 14, "\"" + std::string(5000, 'x') + "\"");
  try {
    read_alignment(write("long.TextGrid", long_class));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown tier class"));
    EXPECT_LT(std::string(e.what()).size(), 400u);
  }
}

TEST_F(LabelIoTest, UnknownExtensionsAndMissingFiles) {
  expect_error("a.txt", "0 100 SIL\n", "not an alignment file");
  try {
    read_alignment(temp("missing.json"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.json: no such file"));
  }
}

}  // namespace
}  // namespace lipmotion::phonetics
