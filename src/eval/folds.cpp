#include "eval/folds.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::eval {
namespace {

// A uniform draw from [0, bound) without modulo bias: rejects the top partial range.
std::uint64_t draw_below(std::mt19937_64& rng, std::uint64_t bound) {
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % bound;
  for (;;) {
    const std::uint64_t value = rng();
    if (value < limit) return value % bound;
  }
}

}  // namespace

std::vector<std::size_t> shuffled_indices(std::size_t n, std::uint64_t seed) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(seed);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[draw_below(rng, i)]);
  return order;
}

std::vector<Partition> k_fold_partitions(std::size_t sequences, std::size_t folds, std::uint64_t seed) {
  if (folds < 2) throw UsageError("cross-validation needs at least 2 folds");
  if (sequences < folds)
    throw Error(
        fmt::format("{} folds need at least {} sequences, but only {} tracks were given", folds, folds, sequences));
  const std::vector<std::size_t> order = shuffled_indices(sequences, seed);
  std::vector<std::size_t> fold_of(sequences);
  std::size_t position = 0;
  for (std::size_t f = 0; f < folds; ++f) {
    const std::size_t size = sequences / folds + (f < sequences % folds ? 1 : 0);
    for (std::size_t i = 0; i < size; ++i) fold_of[order[position++]] = f;
  }
  std::vector<Partition> partitions(folds);
  for (std::size_t s = 0; s < sequences; ++s)
    for (std::size_t f = 0; f < folds; ++f) (fold_of[s] == f ? partitions[f].test : partitions[f].train).push_back(s);
  return partitions;
}

std::string sequence_id(const std::filesystem::path& track_file) {
  std::string name = track_file.filename().string();
  constexpr std::string_view kSuffix = ".track.csv";
  if (name.size() > kSuffix.size() && name.ends_with(kSuffix)) return name.substr(0, name.size() - kSuffix.size());
  return track_file.stem().string();
}

Partition fixed_partition(std::span<const std::string> ids, const std::filesystem::path& split_file) {
  const std::string text = read_file(split_file);
  std::map<std::string, bool, std::less<>> is_test;
  std::size_t number = 0;
  for (const std::string_view raw : split(text, '\n')) {
    ++number;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split_whitespace(line);
    if (fields.size() < 2 || (fields[1] != "train" && fields[1] != "test"))
      throw Error(fmt::format("line {}: expected 'ID train' or 'ID test', got '{}'", number, line), split_file);
    if (!is_test.emplace(std::string(fields[0]), fields[1] == "test").second)
      throw Error(fmt::format("line {}: '{}' is listed twice", number, fields[0]), split_file);
  }
  Partition partition;
  std::vector<std::string> unlisted;
  for (std::size_t s = 0; s < ids.size(); ++s) {
    const auto found = is_test.find(ids[s]);
    if (found == is_test.end())
      unlisted.push_back(ids[s]);
    else
      (found->second ? partition.test : partition.train).push_back(s);
  }
  if (!unlisted.empty()) {
    const std::size_t shown = std::min<std::size_t>(unlisted.size(), 10);
    std::string list =
        fmt::format("{}", fmt::join(unlisted.begin(), unlisted.begin() + static_cast<std::ptrdiff_t>(shown), " "));
    if (shown < unlisted.size()) list += fmt::format(" … ({} in all)", unlisted.size());
    throw Error("the split does not say whether these tracks are for training or testing: " + list, split_file);
  }
  if (partition.train.empty()) throw Error("none of the given tracks is a 'train' track of the split", split_file);
  if (partition.test.empty()) throw Error("none of the given tracks is a 'test' track of the split", split_file);
  return partition;
}

}  // namespace lipmotion::eval
