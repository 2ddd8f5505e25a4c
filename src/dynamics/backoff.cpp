#include "dynamics/backoff.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "phonetics/articulation.hpp"

namespace lipmotion::dynamics {
namespace {

constexpr double kLookaheadSeconds = 0.12;

bool is_rewritten(const Parents& parents, phonetics::PhoneId phone) {
  return !is_fitted(parents, phone) && (phone == phonetics::kAspirate || phonetics::diphthong_parts(phone).has_value());
}

}  // namespace

Parents choose_parents(const std::array<std::size_t, phonetics::kPhoneCount>& counts, std::size_t min_frames) {
  std::array<bool, phonetics::kPhoneCount> fitted{};
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) fitted[p] = counts[p] >= min_frames;
  if (std::none_of(fitted.begin(), fitted.end(), [](bool f) { return f; }))
    throw Error("too little training data: no phone has " + std::to_string(min_frames) +
                " frames (--min-phone-frames)");
  Parents parents{};
  std::string rare, unseen;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const auto phone = static_cast<phonetics::PhoneId>(p);
    parents[p] = fitted[p] ? phone : *phonetics::nearest_phone(phonetics::articulation(phone), fitted);
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (fitted[p]) continue;
    const auto phone = static_cast<phonetics::PhoneId>(p);
    std::string& list = counts[p] == 0 ? unseen : rare;
    if (!list.empty()) list += ", ";
    list += std::string(phonetics::phone_name(phone)) + " -> " + describe_backoff(parents, phone);
    if (counts[p] > 0) list += " (" + std::to_string(counts[p]) + " frames)";
  }
  if (!rare.empty()) warn("phones seen too rarely to fit back off to the nearest fitted phone: {}", rare);
  if (!unseen.empty()) warn("phones absent from the training tracks back off to the nearest fitted phone: {}", unseen);
  return parents;
}

std::size_t backoff_lookahead(const FrameRate& fps) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(kLookaheadSeconds * fps.value())));
}

std::string describe_backoff(const Parents& parents, phonetics::PhoneId phone) {
  const std::string parent(phonetics::phone_name(parents[phone]));
  if (!is_rewritten(parents, phone)) return parent;
  if (phone == phonetics::kAspirate) return "the vowel after it (else " + parent + ")";
  const auto [first, second] = *phonetics::diphthong_parts(phone);
  return std::string(phonetics::phone_name(parents[first])) + " then " +
         std::string(phonetics::phone_name(parents[second]));
}

BackoffRewriter::BackoffRewriter(const Parents& parents, std::size_t lookahead)
    : parents_(parents), lookahead_(std::max<std::size_t>(1, lookahead)), latency_(0), ring_(lookahead_ + 1) {
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (is_rewritten(parents_, static_cast<phonetics::PhoneId>(p))) latency_ = lookahead_;
}

void BackoffRewriter::push(phonetics::PhoneId phone) {
  if (arrived_ - popped_ >= ring_.size()) throw Error("BackoffRewriter: push without pop");
  ring_[arrived_ % ring_.size()] = phone;
  ++arrived_;
}

void BackoffRewriter::finish() { finished_ = true; }

std::optional<phonetics::PhoneId> BackoffRewriter::pop() {
  if (popped_ == arrived_) return std::nullopt;
  const std::size_t run = popped_ > 0 && raw(popped_) == previous_ ? run_index_ + 1 : 0;
  if (!decided(popped_, run)) return std::nullopt;
  run_index_ = run;
  previous_ = raw(popped_);
  return decide(popped_++, run);
}

phonetics::PhoneId BackoffRewriter::onset(phonetics::PhoneId phone) const {
  if (is_rewritten(parents_, phone) && phone != phonetics::kAspirate)
    return parents_[phonetics::diphthong_parts(phone)->first];
  return parents_[phone];
}

// Whether the frames that have arrived settle the frame's rewrite as the whole sequence would:
// at once for a phone that is not rewritten, else once the frames `decide` looks at are known.
bool BackoffRewriter::decided(std::size_t frame, std::size_t run) const {
  const phonetics::PhoneId phone = raw(frame);
  if (finished_ || !is_rewritten(parents_, phone)) return true;
  const std::size_t reach = phone == phonetics::kAspirate ? lookahead_ : std::min(run, lookahead_);
  if (phone != phonetics::kAspirate && run >= lookahead_) return true;
  for (std::size_t next = frame + 1; next <= frame + reach; ++next) {
    if (next >= arrived_) return false;
    if (raw(next) != phone) return true;
  }
  return true;
}

// Looks at most `lookahead_` frames ahead: an HH up to the end of its run, a diphthong's frame i
// of its run up to frame 2i.
phonetics::PhoneId BackoffRewriter::decide(std::size_t frame, std::size_t run) const {
  const phonetics::PhoneId phone = raw(frame);
  if (!is_rewritten(parents_, phone)) return parents_[phone];
  const std::size_t known_end = std::min(arrived_, frame + lookahead_ + 1);
  if (phone == phonetics::kAspirate) {
    for (std::size_t next = frame + 1; next < known_end; ++next) {
      if (raw(next) == phone) continue;
      return phonetics::is_vocalic(raw(next)) ? onset(raw(next)) : parents_[phone];
    }
    return parents_[phone];
  }
  // A diphthong's first half of its run (at most `lookahead_` frames) is its first part: frame
  // i of the run is in the first half when the run reaches frame 2i.
  const auto [first, second] = *phonetics::diphthong_parts(phone);
  bool in_first_half = run < lookahead_;
  for (std::size_t later = frame + 1; in_first_half && later <= frame + run; ++later)
    in_first_half = later < known_end && raw(later) == phone;
  return parents_[in_first_half ? first : second];
}

std::vector<phonetics::PhoneId> rewrite_phones(std::span<const phonetics::PhoneId> phones, const Parents& parents,
                                               std::size_t lookahead) {
  BackoffRewriter rewriter(parents, lookahead);
  std::vector<phonetics::PhoneId> out;
  out.reserve(phones.size());
  for (const phonetics::PhoneId phone : phones) {
    rewriter.push(phone);
    while (const auto resolved = rewriter.pop()) out.push_back(*resolved);
  }
  rewriter.finish();
  while (const auto resolved = rewriter.pop()) out.push_back(*resolved);
  return out;
}

}  // namespace lipmotion::dynamics
