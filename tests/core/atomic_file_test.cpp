#include "core/atomic_file.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
namespace {

using AtomicOutputTest = testing::TempDirTest;

TEST_F(AtomicOutputTest, CommitReplacesTheTarget) {
  const auto target = temp("out.txt");
  write_text_atomically(target, "old");
  write_text_atomically(target, "new");
  EXPECT_EQ(read_file(target), "new");
  EXPECT_EQ(testing::list_files(temp_dir()).size(), 1u);
}

TEST_F(AtomicOutputTest, FailureLeavesTheOldFileAndNoTemporary) {
  const auto target = temp("out.txt");
  write_text_atomically(target, "old");
  EXPECT_THROW(write_atomically(target,
                                [](std::ostream& os) {
                                  os << "partial";
                                  throw Error("interrupted");
                                }),
               Error);
  EXPECT_EQ(read_file(target), "old");
  EXPECT_EQ(testing::list_files(temp_dir()).size(), 1u);
}

TEST_F(AtomicOutputTest, MissingFolderIsAClearError) {
  try {
    write_text_atomically(temp("no/such/dir/out.txt"), "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
}

TEST_F(AtomicOutputTest, RefusesToOverwriteAnInput) {
  const auto input = temp("in.wav");
  write_text_atomically(input, "data");
  EXPECT_THROW(ensure_not_an_input(input, {temp("other.wav"), input}), UsageError);
  EXPECT_THROW(ensure_not_an_input(temp_dir() / "." / "in.wav", {input}), UsageError);
  EXPECT_NO_THROW(ensure_not_an_input(temp("out.csv"), {input}));
}

}  // namespace
}  // namespace lipmotion
