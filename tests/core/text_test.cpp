#include "core/text.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion {
namespace {

TEST(Text, ParsesWholeNumbersOnly) {
  EXPECT_EQ(parse_number(" 1.5 "), 1.5);
  EXPECT_EQ(parse_number("-2e-3"), -2e-3);
  EXPECT_EQ(parse_number("+3"), 3.0);
  EXPECT_FALSE(parse_number("1.5x"));
  EXPECT_FALSE(parse_number(""));
  EXPECT_FALSE(parse_number("nan"));
  EXPECT_FALSE(parse_number("inf"));
  EXPECT_EQ(parse_integer("42"), 42);
  EXPECT_FALSE(parse_integer("4.2"));
}

TEST(Text, Splits) {
  EXPECT_EQ(split("a,,b", ',').size(), 3u);
  const auto words = split_whitespace("  bin\tblue  at ");
  ASSERT_EQ(words.size(), 3u);
  EXPECT_EQ(words[1], "blue");
  EXPECT_EQ(to_upper("ah0"), "AH0");
}

TEST(Text, ReadFileNamesMissingFiles) {
  try {
    read_file("/no/such/file.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "/no/such/file.txt: no such file");
  }
  EXPECT_THROW(read_file("/tmp"), Error);
}

}  // namespace
}  // namespace lipmotion
