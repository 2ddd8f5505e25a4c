#include "align/boundary_corrections.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::align {
namespace {

constexpr double kTimeTolerance = 1e-6;  // seconds; alignment times are whole frames

// Where each word's phones are in `alignment.phones`: the index of its first phone.
std::vector<std::size_t> first_phone_indices(const phonetics::Alignment& alignment) {
  std::vector<std::size_t> first;
  std::size_t next = 0;
  for (const phonetics::WordInterval& word : alignment.words) {
    while (next < alignment.phones.size() && alignment.phones[next].start < word.start - kTimeTolerance) ++next;
    if (next == alignment.phones.size() || std::abs(alignment.phones[next].start - word.start) > kTimeTolerance ||
        word.phones.empty() || next + word.phones.size() > alignment.phones.size())
      throw Error("the alignment's word '" + word.word + "' does not start on one of its phones", alignment.audio);
    first.push_back(next);
    next += word.phones.size();
  }
  return first;
}

PhonePair pair_at(const phonetics::Alignment& alignment, std::size_t boundary) {
  return {alignment.phones[boundary - 1].phone, alignment.phones[boundary].phone};
}

double median(std::vector<double> values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
}

bool same_words(const phonetics::Alignment& a, const phonetics::Alignment& b) {
  if (a.words.size() != b.words.size()) return false;
  for (std::size_t i = 0; i < a.words.size(); ++i)
    if (to_lower(a.words[i].word) != to_lower(b.words[i].word)) return false;
  return true;
}

}  // namespace

void BoundaryCorrectionOptions::validate() const {
  if (min_count < 1) throw UsageError("a boundary correction needs at least one reference boundary");
  if (!(max_shift >= 0.0 && max_shift <= 1.0)) throw UsageError("the largest boundary shift must be 0 to 1 s");
}

BoundaryCorrections BoundaryCorrections::learn(std::span<const phonetics::Alignment> aligned,
                                               std::span<const phonetics::Alignment> references, double frame_shift,
                                               const BoundaryCorrectionOptions& options) {
  options.validate();
  if (aligned.size() != references.size()) throw Error("boundary corrections need one reference per alignment");
  if (!(frame_shift > 0.0)) throw Error("boundary corrections need a positive frame shift");
  std::map<PhonePair, std::vector<double>> errors;
  std::map<WordPair, std::vector<double>> word_pair_errors;
  for (std::size_t u = 0; u < aligned.size(); ++u) {
    const phonetics::Alignment& hyp = aligned[u];
    const phonetics::Alignment& ref = references[u];
    if (!same_words(hyp, ref)) continue;
    for (const WordBoundary& boundary : word_boundaries(hyp)) {
      std::vector<double>& phone_pair = errors[boundary.pair];
      std::vector<double>& word_pair = word_pair_errors[word_pair_at(hyp, boundary)];
      const auto add = [&](double error) {
        phone_pair.push_back(error);
        word_pair.push_back(error);
      };
      if (boundary.starting_word >= 0)
        add(ref.words[static_cast<std::size_t>(boundary.starting_word)].start - boundary.time);
      if (boundary.ending_word >= 0) add(ref.words[static_cast<std::size_t>(boundary.ending_word)].end - boundary.time);
    }
  }
  const double cap = std::floor(options.max_shift / frame_shift + kTimeTolerance) * frame_shift;
  const auto shift_of = [&](const std::vector<double>& values) -> BoundaryShift {
    const double shift = std::round(median(values) / frame_shift) * frame_shift;
    return {std::clamp(shift, -cap, cap), values.size()};
  };
  BoundaryCorrections corrections;
  for (const auto& [pair, values] : errors)
    if (values.size() >= options.min_count) corrections.shifts_[pair] = shift_of(values);
  if (options.word_pair_min_count > 0)
    for (const auto& [pair, values] : word_pair_errors)
      if (values.size() >= options.word_pair_min_count) corrections.word_pair_shifts_[pair] = shift_of(values);
  return corrections;
}

void BoundaryCorrections::set(PhonePair pair, BoundaryShift shift) {
  if (!std::isfinite(shift.seconds) || pair.first >= phonetics::kPhoneCount || pair.second >= phonetics::kPhoneCount)
    throw Error("invalid boundary correction");
  shifts_[pair] = shift;
}

void BoundaryCorrections::set(WordPair pair, BoundaryShift shift) {
  if (!std::isfinite(shift.seconds)) throw Error("invalid boundary correction");
  word_pair_shifts_[{to_lower(pair.first), to_lower(pair.second)}] = shift;
}

std::vector<WordBoundary> word_boundaries(const phonetics::Alignment& alignment) {
  std::vector<WordBoundary> boundaries;  // in time order, one per phone index
  if (alignment.words.empty()) return boundaries;
  const std::vector<std::size_t> first = first_phone_indices(alignment);
  const auto at = [&](std::size_t phone) -> WordBoundary& {
    if (boundaries.empty() || boundaries.back().phone != phone) {
      boundaries.emplace_back();
      boundaries.back().phone = phone;
      boundaries.back().pair = pair_at(alignment, phone);
      boundaries.back().time = alignment.phones[phone].start;
    }
    return boundaries.back();
  };
  for (std::size_t w = 0; w < alignment.words.size(); ++w) {
    const std::size_t end = first[w] + alignment.words[w].phones.size();  // the boundary after its last phone
    if (first[w] > 0) at(first[w]).starting_word = static_cast<int>(w);
    if (end < alignment.phones.size()) at(end).ending_word = static_cast<int>(w);
  }
  return boundaries;
}

WordPair word_pair_at(const phonetics::Alignment& alignment, const WordBoundary& boundary) {
  const auto word = [&](int index) {
    return index < 0 ? std::string() : to_lower(alignment.words[static_cast<std::size_t>(index)].word);
  };
  return {word(boundary.ending_word), word(boundary.starting_word)};
}

void move_word_boundaries(phonetics::Alignment& alignment, double frame_shift,
                          const std::function<double(const WordBoundary&)>& target) {
  if (alignment.words.empty()) return;
  const std::vector<std::size_t> first = first_phone_indices(alignment);
  std::vector<phonetics::PhoneInterval>& phones = alignment.phones;
  // A boundary's pair and time are as enumerated: moving one boundary changes only its own time and
  // the limits of the next.
  for (const WordBoundary& boundary : word_boundaries(alignment)) {
    const std::size_t b = boundary.phone;
    // Both neighbours keep at least one frame; boundaries stay on the frame grid.
    const double lowest = phones[b - 1].start + frame_shift;
    const double highest = phones[b].end - frame_shift;
    if (lowest > highest + kTimeTolerance) continue;
    const double moved = std::round(target(boundary) / frame_shift) * frame_shift;
    const double time = std::clamp(moved, lowest, std::max(lowest, highest));
    phones[b - 1].end = time;
    phones[b].start = time;
  }
  for (std::size_t w = 0; w < alignment.words.size(); ++w) {
    phonetics::WordInterval& word = alignment.words[w];
    const auto begin = phones.begin() + static_cast<std::ptrdiff_t>(first[w]);
    word.phones.assign(begin, begin + static_cast<std::ptrdiff_t>(word.phones.size()));
    word.start = word.phones.front().start;
    word.end = word.phones.back().end;
  }
}

double BoundaryCorrections::shift_at(const phonetics::Alignment& alignment, const WordBoundary& boundary) const {
  if (!word_pair_shifts_.empty()) {
    const auto found = word_pair_shifts_.find(word_pair_at(alignment, boundary));
    if (found != word_pair_shifts_.end()) return found->second.seconds;
  }
  const auto found = shifts_.find(boundary.pair);
  return found == shifts_.end() ? 0.0 : found->second.seconds;
}

void BoundaryCorrections::apply(phonetics::Alignment& alignment, double frame_shift) const {
  if (empty()) return;
  move_word_boundaries(alignment, frame_shift,
                       [&](const WordBoundary& boundary) { return boundary.time + shift_at(alignment, boundary); });
}

}  // namespace lipmotion::align
