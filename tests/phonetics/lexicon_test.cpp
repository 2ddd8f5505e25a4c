#include "phonetics/lexicon.hpp"

#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "phonetics/label_io.hpp"
#include "support/test_support.hpp"

namespace lipmotion::phonetics {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

Pronunciation phones(std::initializer_list<std::string_view> names) {
  Pronunciation p;
  for (const auto name : names) p.push_back(parse_phone(name));
  return p;
}

const Lexicon& cmudict() {
  static const Lexicon lexicon = Lexicon::load();
  return lexicon;
}

TEST(Lexicon, LoadsAllOfCmudictWithVariants) {
  EXPECT_GT(cmudict().size(), 120000u);
  const auto* read = cmudict().find("read");
  ASSERT_NE(read, nullptr);
  EXPECT_THAT(*read, ElementsAre(phones({"R", "EH", "D"}), phones({"R", "IY", "D"})));
  const auto* two = cmudict().find("TWO");  // case-insensitive
  ASSERT_NE(two, nullptr);
  EXPECT_THAT(*two, ElementsAre(phones({"T", "UW"})));
  EXPECT_EQ(cmudict().find("xyzzyqq"), nullptr);
  // Variant entries never become words of their own.
  EXPECT_EQ(cmudict().find("read(2)"), nullptr);
}

TEST(Lexicon, KnowsEveryGridWord) {
  std::set<std::string> words;
  for (const auto& entry : fs::directory_iterator(testing::sample_dir() / "align"))
    for (const WordInterval& w : read_alignment(entry.path()).words) words.insert(w.word);
  EXPECT_EQ(words.size(), 51u);
  for (const std::string& word : words) EXPECT_NE(cmudict().find(word), nullptr) << word;
}

using LexiconFileTest = testing::TempDirTest;

TEST_F(LexiconFileTest, AddedWordsReplaceTheDictionarysAndKeepTheirOwnVariants) {
  Lexicon lexicon = Lexicon::load();
  write_text_atomically(temp("extra.dict"), ";;; comment\nTWO T UW1 UW0\ntwo(2) T OW\nxyzzy Z IH1 Z IY0\n\n");
  lexicon.add_file(temp("extra.dict"));
  EXPECT_THAT(*lexicon.find("two"), ElementsAre(phones({"T", "UW", "UW"}), phones({"T", "OW"})));
  EXPECT_THAT(*lexicon.find("xyzzy"), ElementsAre(phones({"Z", "IH", "Z", "IY"})));
  EXPECT_THAT(*lexicon.find("read"), ::testing::SizeIs(2));  // untouched words stay
}

TEST(Lexicon, SaysTheLetterZBothWays) {
  // CMUdict has only "zee"; GRID's British speakers say "zed", and an aligner given only "zee"
  // refuses their right transcripts.
  EXPECT_THAT(*cmudict().find("z"), ElementsAre(phones({"Z", "IY"}), phones({"Z", "EH", "D"})));
}

TEST_F(LexiconFileTest, ADictionaryWithTheBuiltInVariantsDoesNotGetThemTwice) {
  write_text_atomically(temp("own.dict"), "z Z EH D\nzee Z IY\n");
  const Lexicon own = Lexicon::load(temp("own.dict"));
  EXPECT_THAT(*own.find("z"), ElementsAre(phones({"Z", "EH", "D"})));
}

TEST_F(LexiconFileTest, BadFilesNameFileAndLine) {
  const auto expect_error = [&](const std::string& content, const std::string& part) {
    const fs::path file = temp("bad.dict");
    write_text_atomically(file, content);
    Lexicon lexicon;
    try {
      lexicon.add_file(file);
      ADD_FAILURE() << "no error for " << content;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string()));
      EXPECT_THAT(e.what(), HasSubstr(part));
    }
  };
  expect_error("ok OW K EY\nbad B QQ D\n", "line 2: unknown phone 'QQ'");
  expect_error("ok OW K EY\nlonely\n", "line 2: a word without phones");
  expect_error("", "empty file");
  expect_error("ok OW K \xFF EY\n", "line 1: not UTF-8");
  expect_error(";;; only comments\n", "no dictionary entries");
  Lexicon lexicon;
  EXPECT_THROW(lexicon.add_file(temp("missing.dict")), Error);
}

TEST(NormalizeWords, LowerCasesStripsPunctuationAndSplitsOnBlanksAndHyphens) {
  EXPECT_THAT(normalize_words("  Bin BLUE, at f-two now!  "), ElementsAre("bin", "blue", "at", "f", "two", "now"));
  EXPECT_THAT(normalize_words("Don't say \"'quoted'\" o\xE2\x80\x99"
                              "clock"),
              ElementsAre("don't", "say", "quoted", "o'clock"));
  EXPECT_THAT(normalize_words("(hello)... world?!"), ElementsAre("hello", "world"));
  EXPECT_THAT(normalize_words(" \t-- ... "), ::testing::IsEmpty());
}

TEST(NormalizeWords, SpellsOutNumbers) {
  EXPECT_THAT(normalize_words("2"), ElementsAre("two"));
  EXPECT_THAT(normalize_words("42"), ElementsAre("forty", "two"));
  EXPECT_THAT(normalize_words("0 10 13 20 99"), ElementsAre("zero", "ten", "thirteen", "twenty", "ninety", "nine"));
  EXPECT_THAT(normalize_words("105"), ElementsAre("one", "hundred", "five"));
  EXPECT_THAT(normalize_words("1,500"), ElementsAre("one", "thousand", "five", "hundred"));
  EXPECT_THAT(normalize_words("2000000"), ElementsAre("two", "million"));
  EXPECT_THAT(normalize_words("1001001"), ElementsAre("one", "million", "one", "thousand", "one"));
  EXPECT_THAT(normalize_words("3.05"), ElementsAre("three", "point", "zero", "five"));
  EXPECT_THAT(normalize_words("007"), ElementsAre("zero", "zero", "seven"));
  EXPECT_THAT(normalize_words("at 9."), ElementsAre("at", "nine"));
}

TEST(Pronounce, GivesEveryVariantOfEveryWord) {
  const auto result = pronounce(cmudict(), {"read", "two"});
  ASSERT_EQ(result.size(), 2u);
  EXPECT_EQ(result[0].size(), 2u);
  EXPECT_THAT(result[1], ElementsAre(phones({"T", "UW"})));
  EXPECT_EQ(format_pronunciation(result[1][0]), "T UW");
}

TEST(Pronounce, ListsEveryUnknownWordOnce) {
  try {
    pronounce(cmudict(), {"blorpz", "the", "zzxq", "blorpz"});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown words: blorpz, zzxq (add them with --lexicon FILE)");
  }
}

TEST(Pronounce, GuessesAreAddedForUnknownWordsOnly) {
  Lexicon lexicon = cmudict();
  std::vector<std::string> asked;
  const PronunciationGuesser guess = [&](std::string_view word) {
    asked.emplace_back(word);
    return phones({"B", "L", "AO", "R", "P", "S"});
  };
  EXPECT_THAT(unknown_words(lexicon, {"blorpz", "the", "blorpz", "zzxq"}), ElementsAre("blorpz", "zzxq"));
  add_guesses(lexicon, {"blorpz", "the", "blorpz"}, guess);
  EXPECT_THAT(asked, ElementsAre("blorpz"));  // once, and never for a known word
  ASSERT_NE(lexicon.find("BLORPZ"), nullptr);
  EXPECT_THAT(*lexicon.find("blorpz"), ElementsAre(phones({"B", "L", "AO", "R", "P", "S"})));
  EXPECT_EQ(lexicon.find("the")->size(), cmudict().find("the")->size());
  EXPECT_TRUE(unknown_words(lexicon, {"blorpz", "the"}).empty());
  // A guesser that has nothing for a word stops with its error.
  const PronunciationGuesser none = [](std::string_view) -> Pronunciation { throw Error("no phones"); };
  EXPECT_THROW(add_guesses(lexicon, {"zzxq"}, none), Error);
  EXPECT_EQ(lexicon.find("zzxq"), nullptr);
}

}  // namespace
}  // namespace lipmotion::phonetics
