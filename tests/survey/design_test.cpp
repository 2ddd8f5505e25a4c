// The per-participant design: every method against every other twice, once on each side, on
// one clip per pair, in an order that the seed reproduces.
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "survey/design.hpp"

namespace lipmotion::survey {
namespace {

const std::vector<std::string> kMethods = {"real", "dpds", "slds", "brand"};

std::vector<std::string> clip_names(std::size_t n) {
  std::vector<std::string> clips;
  for (std::size_t i = 0; i < n; ++i) clips.push_back("clip" + std::to_string(i));
  return clips;
}

TEST(Design, EveryPairOfMethodsTwiceOncePerSide) {
  const std::vector<std::string> clips = clip_names(30);
  for (std::uint64_t participant = 0; participant < 50; ++participant) {
    const std::vector<Trial> trials = make_design(kMethods, clips, participant_seed(7, participant));
    ASSERT_EQ(trials.size(), 12u);
    std::set<std::pair<std::string, std::string>> ordered;
    std::map<std::set<std::string>, int> unordered;
    std::map<std::string, int> on_left;
    for (std::size_t k = 0; k < trials.size(); ++k) {
      const Trial& t = trials[k];
      EXPECT_EQ(t.pair, k + 1);
      EXPECT_NE(t.left_method, t.right_method);
      EXPECT_TRUE(ordered.insert({t.left_method, t.right_method}).second) << t.left_method << " vs " << t.right_method;
      ++unordered[{t.left_method, t.right_method}];
      ++on_left[t.left_method];
    }
    EXPECT_EQ(unordered.size(), 6u);
    for (const auto& [pair, count] : unordered) EXPECT_EQ(count, 2);
    for (const std::string& method : kMethods) EXPECT_EQ(on_left[method], 3) << method;
  }
}

TEST(Design, EachPairIsOneClipAndClipsAreNotRepeatedWhileThePoolLasts) {
  const std::vector<std::string> clips = clip_names(30);
  const std::vector<Trial> trials = make_design(kMethods, clips, 3);
  std::set<std::string> seen;
  for (const Trial& t : trials) {
    EXPECT_NE(std::find(clips.begin(), clips.end(), t.clip), clips.end());
    seen.insert(t.clip);
  }
  EXPECT_EQ(seen.size(), trials.size());
  // Fewer clips than pairs: the deck is dealt again, each clip used as evenly as possible.
  const std::vector<std::string> few = clip_names(5);
  std::map<std::string, int> uses;
  for (const Trial& t : make_design(kMethods, few, 3)) ++uses[t.clip];
  ASSERT_EQ(uses.size(), 5u);
  for (const auto& [clip, count] : uses) EXPECT_TRUE(count == 2 || count == 3) << clip << " " << count;
}

TEST(Design, TheSeedReproducesTheOrderAndDifferentSeedsDiffer) {
  const std::vector<std::string> clips = clip_names(30);
  const auto key = [](const std::vector<Trial>& trials) {
    std::vector<std::string> out;
    for (const Trial& t : trials) out.push_back(t.clip + ":" + t.left_method + ":" + t.right_method);
    return out;
  };
  EXPECT_EQ(key(make_design(kMethods, clips, 42)), key(make_design(kMethods, clips, 42)));
  EXPECT_NE(key(make_design(kMethods, clips, 42)), key(make_design(kMethods, clips, 43)));
  EXPECT_NE(participant_seed(1, 0), participant_seed(1, 1));
  EXPECT_NE(participant_seed(1, 0), participant_seed(2, 0));
  EXPECT_EQ(participant_seed(5, 9), participant_seed(5, 9));
}

TEST(Design, OrderIsRandomisedAcrossParticipants) {
  // Over 240 participants every ordered pair comes first now and then (each has a 1/12 chance).
  const std::vector<std::string> clips = clip_names(30);
  std::map<std::pair<std::string, std::string>, int> first;
  std::map<std::string, int> first_clip;
  for (std::uint64_t p = 0; p < 240; ++p) {
    const Trial t = make_design(kMethods, clips, participant_seed(1, p)).front();
    ++first[{t.left_method, t.right_method}];
    ++first_clip[t.clip];
  }
  EXPECT_EQ(first.size(), 12u);
  for (const auto& [pair, count] : first) EXPECT_GT(count, 5) << pair.first << " vs " << pair.second;
  EXPECT_GT(first_clip.size(), 20u);
}

TEST(Design, TwoMethodsGiveTwoPairs) {
  const std::vector<std::string> two = {"real", "dpds"};
  const std::vector<Trial> trials = make_design(two, clip_names(1), 0);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[0].left_method, trials[1].right_method);
  EXPECT_EQ(trials[0].clip, "clip0");
}

TEST(Design, RefusesTooFewMethodsNoClipsAndDuplicates) {
  const std::vector<std::string> one = {"real"};
  EXPECT_THROW(make_design(one, clip_names(3), 0), Error);
  EXPECT_THROW(make_design(kMethods, clip_names(0), 0), Error);
  const std::vector<std::string> twice = {"real", "dpds", "real"};
  EXPECT_THROW(make_design(twice, clip_names(3), 0), Error);
  const std::vector<std::string> same_clip = {"a", "a"};
  EXPECT_THROW(make_design(kMethods, same_clip, 0), Error);
}

TEST(RandomToken, IsHexOfTheAskedLengthAndNotRepeated) {
  const std::string a = random_token(), b = random_token();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, b);
  EXPECT_EQ(random_token(8).size(), 16u);
}

}  // namespace
}  // namespace lipmotion::survey
