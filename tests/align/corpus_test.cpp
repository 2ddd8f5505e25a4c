#include "align/corpus.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::align {
namespace {

namespace fs = std::filesystem;

class Corpus : public testing::TempDirTest {
 protected:
  fs::path put(const std::string& relative, const std::string& content = "x\n") {
    const fs::path path = temp(relative);
    fs::create_directories(path.parent_path());
    testing::write_file(path, content);
    return path;
  }
  CorpusOptions options(const std::string& root, const std::string& transcripts = {}) const {
    CorpusOptions o;
    o.roots = {temp(root)};
    if (!transcripts.empty()) o.transcripts = temp(transcripts);
    return o;
  }
};

TEST_F(Corpus, FindsEveryTranscriptKindAndPrefersPlainWords) {
  put("media/a.wav");
  put("media/b.mpg");
  put("media/c.mp4");
  put("media/d.flac");
  put("media/a.txt");
  put("media/a.json");  // a.txt wins: plain words first
  put("words/b.json");
  put("words/c.TextGrid");
  put("words/d.align");
  put("media/notes.json");  // no media file of that stem: ignored
  const std::vector<CorpusEntry> entries = find_corpus(options("media", "words"));
  ASSERT_EQ(entries.size(), 4u);
  EXPECT_EQ(entries[0].id, "a");
  EXPECT_EQ(entries[0].transcript, temp("media/a.txt"));
  EXPECT_EQ(entries[1].transcript, temp("words/b.json"));
  EXPECT_EQ(entries[2].transcript, temp("words/c.TextGrid"));
  EXPECT_EQ(entries[3].transcript, temp("words/d.align"));
}

TEST(CorpusTranscript, PlainTextIsTheTxtKindWhateverItsCase) {
  EXPECT_TRUE(is_plain_text_transcript("a/b.txt"));
  EXPECT_TRUE(is_plain_text_transcript("a/b.TXT"));
  EXPECT_FALSE(is_plain_text_transcript("a/b.align"));
  EXPECT_FALSE(is_plain_text_transcript("a/b.json"));
  EXPECT_FALSE(is_plain_text_transcript("a/b.TextGrid"));
}

TEST_F(Corpus, TranscriptBesideTheMediaComesFirst) {
  put("media/a.wav");
  put("media/a.align");
  put("words/a.txt");
  const std::vector<CorpusEntry> entries = find_corpus(options("media", "words"));
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].transcript, temp("media/a.align"));
}

TEST_F(Corpus, SplitSelectsOneRole) {
  put("media/a.wav", "");
  put("media/b.wav", "");
  put("media/a.txt");
  put("media/b.txt");
  put("split.tsv", "# id role\na\ttrain\nb\ttest\n");
  CorpusOptions o = options("media");
  o.split = temp("split.tsv");
  o.role = "test";
  const std::vector<CorpusEntry> entries = find_corpus(o);
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].id, "b");
}

TEST_F(Corpus, ListingKeepsMediaWithoutTranscriptsForTheCallerToJudge) {
  put("media/talk.mp4");
  put("media/talk.srt");  // a long recording's subtitles: no transcript the aligner reads
  put("media/b.wav");
  put("media/b.txt");
  const std::vector<CorpusEntry> listed = list_corpus(options("media"));
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].id, "b");
  EXPECT_EQ(listed[0].transcript, temp("media/b.txt"));
  EXPECT_EQ(listed[1].id, "talk");
  EXPECT_TRUE(listed[1].transcript.empty());
  fs::remove(temp("media/b.txt"));
  EXPECT_EQ(list_corpus(options("media")).size(), 2u);  // none transcribed: still a listing
  EXPECT_THROW(find_corpus(options("media")), Error);
}

TEST_F(Corpus, ProblemsAreErrors) {
  put("media/a.wav");
  EXPECT_THROW(find_corpus(options("media")), Error);  // no transcript at all
  put("media/a.txt");
  put("more/a.mp4");
  CorpusOptions two = options("media");
  two.roots.push_back(temp("more"));
  EXPECT_THROW(find_corpus(two), Error);  // two media files with ID a
  put("split.tsv", "a\ttrain\nz\ttrain\n");
  CorpusOptions split = options("media");
  split.split = temp("split.tsv");
  split.role = "train";
  EXPECT_THROW(find_corpus(split), Error);  // z has no media file
  EXPECT_THROW(find_corpus(options("nowhere")), Error);
  CorpusOptions half = options("media");
  half.role = "train";
  EXPECT_THROW(find_corpus(half), UsageError);
}

}  // namespace
}  // namespace lipmotion::align
