#include "core/error.hpp"

#include <gtest/gtest.h>

namespace lipmotion {
namespace {

TEST(Error, NamesTheFile) {
  const Error e("not a readable audio file", "clip.wav");
  EXPECT_STREQ(e.what(), "clip.wav: not a readable audio file");
  EXPECT_EQ(e.file(), "clip.wav");
}

TEST(Error, DescribeJoinsNestedCausesOnOneLine) {
  try {
    try {
      throw Error("bad number 'x'\non line 3", "a.csv");
    } catch (...) {
      std::throw_with_nested(Error("cannot read corpus", "dir"));
    }
  } catch (const std::exception& e) {
    EXPECT_EQ(describe(e), "dir: cannot read corpus: a.csv: bad number 'x' on line 3");
    EXPECT_FALSE(is_usage_error(e));
  }
}

TEST(Error, UsageErrorIsFoundThroughNesting) {
  try {
    try {
      throw UsageError("--fps must be positive");
    } catch (...) {
      std::throw_with_nested(Error("generate"));
    }
  } catch (const std::exception& e) {
    EXPECT_TRUE(is_usage_error(e));
  }
}

}  // namespace
}  // namespace lipmotion
