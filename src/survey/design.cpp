#include "survey/design.hpp"

#include <random>
#include <set>

#include <fmt/format.h>

#include "core/error.hpp"
#include "eval/folds.hpp"

namespace lipmotion::survey {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

void require_distinct(std::span<const std::string> names, const char* what) {
  std::set<std::string> seen;
  for (const std::string& name : names)
    if (!seen.insert(name).second) throw Error(fmt::format("the {} '{}' is listed twice", what, name));
}

}  // namespace

std::uint64_t participant_seed(std::uint64_t test_seed, std::uint64_t ordinal) {
  return splitmix64(splitmix64(test_seed) ^ ordinal);
}

std::vector<Trial> make_design(std::span<const std::string> methods, std::span<const std::string> clips,
                               std::uint64_t seed) {
  if (methods.size() < 2)
    throw Error(fmt::format("a forced-choice test needs at least 2 methods to compare, not {}", methods.size()));
  if (clips.empty()) throw Error("a forced-choice test needs at least one clip");
  require_distinct(methods, "method");
  require_distinct(clips, "clip");

  struct Sides {
    std::size_t left, right;
  };
  std::vector<Sides> ordered;
  for (std::size_t a = 0; a < methods.size(); ++a)
    for (std::size_t b = 0; b < methods.size(); ++b)
      if (a != b) ordered.push_back({a, b});
  // Two independent streams from the one seed: the pairs' order, and the clips' deck.
  const std::vector<std::size_t> order = eval::shuffled_indices(ordered.size(), seed);
  std::uint64_t deck_seed = splitmix64(seed);
  std::vector<std::size_t> deck;
  std::vector<Trial> trials;
  trials.reserve(ordered.size());
  for (const std::size_t k : order) {
    if (deck.empty()) {
      deck = eval::shuffled_indices(clips.size(), deck_seed);
      deck_seed = splitmix64(deck_seed);
    }
    const std::size_t clip = deck.back();
    deck.pop_back();
    trials.push_back({trials.size() + 1, clips[clip], methods[ordered[k].left], methods[ordered[k].right]});
  }
  return trials;
}

std::string random_token(std::size_t bytes) {
  std::random_device entropy;
  std::string token;
  token.reserve(2 * bytes);
  for (std::size_t i = 0; i < bytes; ++i) token += fmt::format("{:02x}", entropy() & 0xffU);
  return token;
}

}  // namespace lipmotion::survey
