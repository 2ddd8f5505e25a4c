// Each participant's sequence of pairs, as the paper's test: every method is pitted against every
// other twice, once on each side (left or right, so that a bias towards a side cancels), in
// random order; the two videos of a pair are of the same clip (they share the original sound),
// and the clips are drawn at random. With m methods a participant judges m(m − 1) pairs (12 for
// the paper's four). The design is a function of the test's seed and the participant's ordinal,
// so every session can be rebuilt.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace lipmotion::survey {

struct Trial {
  std::size_t pair = 0;  // 1-based position in the participant's session
  std::string clip;
  std::string left_method;
  std::string right_method;
};

// The design seed of the participant with this 0-based ordinal (a SplitMix64 mix, so that
// neighbouring ordinals get unrelated sequences).
std::uint64_t participant_seed(std::uint64_t test_seed, std::uint64_t ordinal);

// The trials for one participant. Clips are dealt without replacement from a shuffled deck
// (reshuffled when it runs out), so a participant sees as many different sentences as the pool
// allows. Error when there are fewer than two methods, duplicate methods or clips, or no clip.
std::vector<Trial> make_design(std::span<const std::string> methods, std::span<const std::string> clips,
                               std::uint64_t seed);

// A random token of `bytes` bytes as lower-case hex, from the system's entropy source: for ids
// that must not be guessable (participants) or reveal anything (videos).
std::string random_token(std::size_t bytes = 16);

}  // namespace lipmotion::survey
