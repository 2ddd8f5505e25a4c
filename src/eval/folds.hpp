// How sequences are divided into training and test sets: k folds by sequence count (as the
// paper: "based on the number of sequences in each set rather than the total amount of data"),
// or one fixed train/test list.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace lipmotion::eval {

// Indices into the list of sequences, each in increasing order.
struct Partition {
  std::vector<std::size_t> train;
  std::vector<std::size_t> test;
};

// A permutation of 0 … n−1 from a Fisher–Yates shuffle driven by a 64-bit Mersenne Twister.
// The bounded draws are written out here (not std::uniform_int_distribution, whose algorithm
// the standard leaves to each library), so a seed gives the same folds with any compiler.
std::vector<std::size_t> shuffled_indices(std::size_t n, std::uint64_t seed);

// Shuffles the sequences and cuts them into `folds` test sets whose sizes differ by at most one
// (the first n mod k folds have one more); each partition trains on all the other sequences.
// Error when folds < 2 or there are fewer sequences than folds.
std::vector<Partition> k_fold_partitions(std::size_t sequences, std::size_t folds, std::uint64_t seed);

// One partition from a split file in the form of data/grid_s1/SPLIT.tsv: lines `ID ROLE …`
// (blank- or tab-separated, further columns ignored, `#` comments), ROLE `train` or `test`.
// `ids` are the sequences' ids (a track file's name without `.track.csv`). Sequences may be a
// subset of the file's; Error (naming the file) for a sequence the file does not list, a
// malformed line, an id listed twice, or an empty train or test side.
Partition fixed_partition(std::span<const std::string> ids, const std::filesystem::path& split_file);

// The id of a track file: its name without `.track.csv` (or without its last extension).
std::string sequence_id(const std::filesystem::path& track_file);

}  // namespace lipmotion::eval
