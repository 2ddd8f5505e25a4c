#include "survey/analysis.hpp"

#include <algorithm>
#include <map>
#include <set>

#include <fmt/format.h>

#include "core/error.hpp"

namespace lipmotion::survey {
namespace {

std::size_t index_of(std::span<const std::string> methods, const std::string& method) {
  const auto found = std::find(methods.begin(), methods.end(), method);
  if (found == methods.end())
    throw Error(fmt::format("a response names the method '{}', which the test does not have", method));
  return static_cast<std::size_t>(found - methods.begin());
}

}  // namespace

const PairwiseCounts& Analysis::pair(const std::string& x, const std::string& y) const {
  for (const PairwiseCounts& p : pairs)
    if ((p.a == x && p.b == y) || (p.a == y && p.b == x)) return p;
  throw Error(fmt::format("no pair of methods '{}' and '{}' in the analysis", x, y));
}

Analysis analyse(std::span<const std::string> methods, std::span<const Response> responses,
                 std::span<const ParticipantRecord> participants, bool complete_only) {
  Analysis result;
  result.methods.assign(methods.begin(), methods.end());
  result.complete_only = complete_only;
  const std::size_t m = methods.size();
  for (std::size_t a = 0; a < m; ++a)
    for (std::size_t b = a + 1; b < m; ++b) result.pairs.push_back({methods[a], methods[b], 0, 0, 0, 1.0, 1.0});
  // Pairs are stored row by row of the upper triangle: (a, b) with a < b.
  const auto pair_slot = [m](std::size_t a, std::size_t b) { return a * m - a * (a + 1) / 2 + (b - a - 1); };
  std::vector<std::size_t> shown(m, 0), chosen(m, 0), undecided(m, 0), other(m, 0);

  std::set<std::int64_t> incomplete;
  std::map<std::int64_t, ParticipantSummary> people;
  for (const ParticipantRecord& p : participants) {
    ParticipantSummary summary;
    summary.ordinal = p.ordinal;
    summary.pairs = p.pairs;
    summary.answered = p.answered;
    people[p.ordinal] = summary;
    if (!summary.complete()) incomplete.insert(p.ordinal);
  }
  std::map<std::int64_t, std::vector<double>> times_of;
  std::vector<double> times;
  for (const Response& r : responses) {
    if (complete_only && (incomplete.contains(r.participant) || !people.contains(r.participant))) {
      ++result.excluded_responses;
      continue;
    }
    ++result.responses;
    const std::size_t left = index_of(methods, r.left_method), right = index_of(methods, r.right_method);
    if (left == right) throw Error(fmt::format("a response compares the method '{}' with itself", r.left_method));
    PairwiseCounts& counts = result.pairs[pair_slot(std::min(left, right), std::max(left, right))];
    ++shown[left];
    ++shown[right];
    ParticipantSummary& person = people[r.participant];
    person.ordinal = r.participant;
    switch (r.choice) {
      case Choice::left:
      case Choice::right: {
        const bool left_chosen = r.choice == Choice::left;
        const std::size_t winner = left_chosen ? left : right, loser = left_chosen ? right : left;
        ++chosen[winner];
        ++other[loser];
        ++(winner < loser ? counts.prefer_a : counts.prefer_b);
        ++(left_chosen ? result.sides.left : result.sides.right);
        ++(left_chosen ? person.left : person.right);
        break;
      }
      case Choice::undecided:
        ++counts.undecided;
        ++undecided[left];
        ++undecided[right];
        ++result.sides.undecided;
        ++person.undecided;
        break;
    }
    if (r.response_seconds) {
      times.push_back(*r.response_seconds);
      times_of[r.participant].push_back(*r.response_seconds);
    }
  }

  std::vector<double> p_values;
  for (PairwiseCounts& p : result.pairs) {
    p.p_value = sign_test_p_value(p.prefer_a, p.prefer_a + p.prefer_b);
    p_values.push_back(p.p_value);
  }
  const std::vector<double> holm = holm_adjusted(p_values);
  for (std::size_t k = 0; k < result.pairs.size(); ++k) result.pairs[k].p_holm = holm[k];

  for (std::size_t k = 0; k < m; ++k)
    result.shares.push_back({methods[k], shown[k], undecided[k], other[k], wilson_interval(chosen[k], shown[k])});
  result.ranking.assign(methods.begin(), methods.end());
  std::stable_sort(result.ranking.begin(), result.ranking.end(), [&](const std::string& x, const std::string& y) {
    return result.shares[index_of(methods, x)].judged_real.proportion >
           result.shares[index_of(methods, y)].judged_real.proportion;
  });
  for (std::size_t k = 0; k < result.ranking.size(); ++k) {
    if (k > 0) {
      const PairwiseCounts& between = result.pair(result.ranking[k - 1], result.ranking[k]);
      result.ranking_text += between.p_holm < kSignificance ? " ≻ " : " ≈ ";
    }
    result.ranking_text += result.ranking[k];
  }

  result.sides.p_value = sign_test_p_value(result.sides.left, result.sides.left + result.sides.right);
  for (auto& [ordinal, person] : people) {
    if (complete_only && !person.complete()) continue;
    if (const auto found = times_of.find(ordinal); found != times_of.end())
      person.median_response_seconds = median(found->second);
    result.participants.push_back(person);
  }
  if (!times.empty()) result.median_response_seconds = median(times);
  return result;
}

}  // namespace lipmotion::survey
