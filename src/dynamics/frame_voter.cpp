#include "dynamics/frame_voter.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"
#include "phonetics/frame_labels.hpp"

namespace lipmotion::dynamics {
namespace {
// As in label_frames: a later phone must cover more than this (seconds) more to win a frame.
constexpr double kTieTolerance = 1e-9;
}  // namespace

void FrameVoter::complete(std::vector<phonetics::PhoneId>& completed) {
  completed.push_back(covered_ ? phone_ : phonetics::kNoPhone);
  ++next_;
  covered_ = false;
  best_ = 0.0;
  phone_ = phonetics::kNoPhone;
}

void FrameVoter::add(const phonetics::PhoneInterval& interval, std::vector<phonetics::PhoneId>& completed) {
  if (!std::isfinite(interval.start) || !std::isfinite(interval.end) || interval.start < 0.0 ||
      !(interval.end > interval.start))
    throw Error(fmt::format("phone interval {} .. {} s is empty or not a time span", interval.start, interval.end));
  if (interval.start < last_end_ - kTieTolerance)
    throw Error(fmt::format("phone interval starting at {} s overlaps the previous one (ending at {} s)",
                            interval.start, last_end_));
  last_end_ = interval.end;
  for (;;) {
    const double frame_start = fps_.frame_time(static_cast<std::int64_t>(next_));
    const double frame_end = fps_.frame_time(static_cast<std::int64_t>(next_ + 1));
    if (frame_start >= interval.end) return;
    const double overlap = std::min(interval.end, frame_end) - std::max(interval.start, frame_start);
    if (overlap > 0.0 && (!covered_ || overlap > best_ + kTieTolerance)) {
      covered_ = true;
      best_ = overlap;
      phone_ = interval.phone;
    }
    if (frame_end > interval.end) return;  // the frame goes on into the next interval
    complete(completed);
  }
}

void FrameVoter::finish(std::vector<phonetics::PhoneId>& completed) {
  const std::size_t frames = phonetics::frame_count_for(last_end_, fps_);
  while (next_ < frames) complete(completed);
}

}  // namespace lipmotion::dynamics
