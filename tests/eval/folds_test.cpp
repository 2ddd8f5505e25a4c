// Folds by sequence count: disjoint, covering, balanced, deterministic; fixed split files.
#include <algorithm>
#include <fstream>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "eval/folds.hpp"
#include "support/test_support.hpp"

namespace lipmotion::eval {
namespace {

using ::testing::HasSubstr;

TEST(Folds, AreDisjointCoveringAndBalanced) {
  for (const auto& [n, k] :
       std::vector<std::pair<std::size_t, std::size_t>>{{20, 3}, {10, 10}, {23, 10}, {400, 10}, {7, 2}}) {
    const std::vector<Partition> folds = k_fold_partitions(n, k, 5);
    ASSERT_EQ(folds.size(), k);
    std::vector<int> seen(n, 0);
    for (std::size_t f = 0; f < k; ++f) {
      const Partition& p = folds[f];
      // The first n mod k folds hold one sequence more.
      EXPECT_EQ(p.test.size(), n / k + (f < n % k ? 1 : 0)) << n << " " << k << " fold " << f;
      EXPECT_EQ(p.train.size() + p.test.size(), n);
      EXPECT_TRUE(std::is_sorted(p.test.begin(), p.test.end()));
      EXPECT_TRUE(std::is_sorted(p.train.begin(), p.train.end()));
      std::vector<std::size_t> all;
      std::set_union(p.train.begin(), p.train.end(), p.test.begin(), p.test.end(), std::back_inserter(all));
      EXPECT_EQ(all.size(), n) << "train and test overlap";
      for (const std::size_t s : p.test) ++seen[s];
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; })) << "each sequence is tested once";
  }
}

TEST(Folds, AreDeterministicGivenTheSeedAndShuffled) {
  const auto a = k_fold_partitions(50, 10, 2007), b = k_fold_partitions(50, 10, 2007), c = k_fold_partitions(50, 10, 8);
  for (std::size_t f = 0; f < a.size(); ++f) EXPECT_EQ(a[f].test, b[f].test);
  bool differs = false;
  for (std::size_t f = 0; f < a.size(); ++f) differs = differs || a[f].test != c[f].test;
  EXPECT_TRUE(differs);
  // Not the file order: the first fold is not simply 0 … 4.
  EXPECT_NE(a[0].test, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  // The shuffle is written out over the standard's Mersenne Twister, so it is the same with
  // every compiler and library: this is the permutation seed 2007 gives.
  EXPECT_EQ(shuffled_indices(10, 2007), (std::vector<std::size_t>{4, 3, 5, 0, 2, 7, 6, 1, 8, 9}));
  const std::vector<std::size_t> order = shuffled_indices(1000, 1);
  EXPECT_EQ(std::set<std::size_t>(order.begin(), order.end()).size(), 1000u);
}

TEST(Folds, RejectTooFewFoldsOrSequences) {
  EXPECT_THROW(k_fold_partitions(10, 1, 0), UsageError);
  try {
    k_fold_partitions(7, 10, 0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("10 folds need at least 10 sequences"));
  }
}

class FixedSplit : public testing::TempDirTest {
 protected:
  std::filesystem::path split(const std::string& text) {
    const auto file = temp("SPLIT.tsv");
    std::ofstream(file) << text;
    return file;
  }
};

TEST_F(FixedSplit, ReadsTheGridSplitForm) {
  const std::vector<std::string> ids = {"b", "a", "c", "d"};
  const auto file =
      split("# a comment\n# id\trole\tembedded\na\ttrain\tno\nb\ttest\tyes\n\nc train\nd\ttest\nz\ttrain\n");
  const Partition p = fixed_partition(ids, file);
  EXPECT_EQ(p.train, (std::vector<std::size_t>{1, 2}));
  EXPECT_EQ(p.test, (std::vector<std::size_t>{0, 3}));
}

TEST_F(FixedSplit, BadFilesAreClearErrors) {
  const std::vector<std::string> ids = {"a", "b", "c"};
  const auto message = [&](const std::string& text) {
    try {
      fixed_partition(ids, split(text));
    } catch (const Error& e) {
      EXPECT_EQ(e.file().filename(), "SPLIT.tsv");
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("a train\nb test\n"), HasSubstr("training or testing: c"));
  EXPECT_THAT(message("a train\nb test\nc validate\n"), HasSubstr("line 3"));
  EXPECT_THAT(message("a train\nb test\nc test\nb train\n"), HasSubstr("listed twice"));
  EXPECT_THAT(message("a train\nb train\nc train\n"), HasSubstr("'test' track"));
  EXPECT_THAT(message("a test\nb test\nc test\n"), HasSubstr("'train' track"));
  EXPECT_THROW(fixed_partition(ids, temp("missing.tsv")), Error);
}

TEST(Folds, SequenceIds) {
  EXPECT_EQ(sequence_id("/x/bbaf2n.track.csv"), "bbaf2n");
  EXPECT_EQ(sequence_id("clip.csv"), "clip");
}

}  // namespace
}  // namespace lipmotion::eval
