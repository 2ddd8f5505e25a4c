#include "phonetics/phone_set.hpp"

#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::phonetics {
namespace {

TEST(PhoneSet, FindsLabelsWithStressAndSilenceAliases) {
  EXPECT_EQ(phone_name(parse_phone("ah0")), "AH");
  EXPECT_EQ(parse_phone("sp"), kSilence);
  EXPECT_EQ(parse_phone("SIL"), kSilence);
  EXPECT_EQ(parse_phone("-"), kNoPhone);
  EXPECT_THROW(parse_phone("XX"), Error);
}

TEST(PhoneEditDistance, CountsSubstitutionsInsertionsAndDeletions) {
  const std::vector<PhoneId> a{1, 2, 3}, b{1, 3}, c{1, 4, 3, 5};
  EXPECT_EQ(phone_edit_distance(a, a), 0u);
  EXPECT_EQ(phone_edit_distance(a, b), 1u);
  EXPECT_EQ(phone_edit_distance(a, c), 2u);
  EXPECT_EQ(phone_edit_distance({}, c), 4u);
  EXPECT_EQ(phone_edit_distance(c, {}), 4u);
}

}  // namespace
}  // namespace lipmotion::phonetics
