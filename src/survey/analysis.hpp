// The analysis of a forced-choice test, as the paper's Table 1 and beyond it:
//   - for each pair of methods {A, B}: how often A was chosen as the real video, how often the
//     participant could not decide, how often B was chosen, both sides pooled; with the exact
//     two-sided sign test of "A and B are chosen equally often" on the decided answers (and
//     Holm's adjustment over all pairs);
//   - per method: the share of its appearances in which it was chosen as real, with Wilson's
//     95 % interval (the appearances of one participant are not independent: read the interval
//     as descriptive when participants differ a lot);
//   - a ranking in the paper's notation ("dpds ≈ real ≻ brand ≻ slds"): methods by that share,
//     "≻" between neighbours whose pairwise test rejects at 5 % after Holm, else "≈";
//   - side bias: left versus right chosen over all decided answers (sign test);
//   - per participant: answers, left/right/undecided counts, median response time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "survey/statistics.hpp"
#include "survey/store.hpp"

namespace lipmotion::survey {

inline constexpr double kSignificance = 0.05;

struct PairwiseCounts {
  std::string a, b;  // a before b in the test's method order
  std::size_t prefer_a = 0, undecided = 0, prefer_b = 0;
  double p_value = 1.0;  // sign test on prefer_a vs prefer_b
  double p_holm = 1.0;   // adjusted over all pairs
  std::size_t total() const { return prefer_a + undecided + prefer_b; }
};

struct MethodShare {
  std::string method;
  std::size_t shown = 0;      // pairs it appeared in
  std::size_t undecided = 0;  // of those, answered "cannot decide"
  std::size_t other_chosen = 0;
  ProportionInterval judged_real;  // chosen as real, out of `shown`
};

struct SideCounts {
  std::size_t left = 0, right = 0, undecided = 0;
  double p_value = 1.0;  // sign test on left vs right
};

struct ParticipantSummary {
  std::int64_t ordinal = 0;
  std::size_t pairs = 0, answered = 0;
  std::size_t left = 0, right = 0, undecided = 0;
  std::optional<double> median_response_seconds;
  bool complete() const { return answered == pairs && pairs > 0; }
};

struct Analysis {
  std::vector<std::string> methods;
  std::vector<PairwiseCounts> pairs;  // every unordered pair, in method order
  std::vector<MethodShare> shares;    // in method order
  std::vector<std::string> ranking;   // methods, most often judged real first
  std::string ranking_text;           // "dpds ≈ real ≻ brand ≻ slds"
  SideCounts sides;
  std::vector<ParticipantSummary> participants;
  std::size_t responses = 0;           // answers counted
  std::size_t excluded_responses = 0;  // answers of incomplete sessions left out (complete_only)
  std::optional<double> median_response_seconds;
  bool complete_only = false;

  const PairwiseCounts& pair(const std::string& x, const std::string& y) const;
};

// Tabulates the answers. With `complete_only`, only participants who answered every pair count
// (the design is balanced only over whole sessions). Error for an answer naming a method that
// is not among `methods` (a damaged or foreign database).
Analysis analyse(std::span<const std::string> methods, std::span<const Response> responses,
                 std::span<const ParticipantRecord> participants, bool complete_only = false);

}  // namespace lipmotion::survey
