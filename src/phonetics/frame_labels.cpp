#include "phonetics/frame_labels.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"

namespace lipmotion::phonetics {
namespace {
constexpr double kTieTolerance = 1e-9;  // seconds
}

std::size_t frame_count_for(double duration, FrameRate fps) {
  if (!std::isfinite(duration) || duration * fps.value() > 1e15)
    throw Error(fmt::format("cannot count the frames of {} s", duration));
  if (!(duration > 0.0)) return 0;
  return static_cast<std::size_t>(fps.frames_in(duration));
}

std::vector<PhoneId> label_frames(const std::vector<PhoneInterval>& phones, FrameRate fps, std::size_t frame_count) {
  std::vector<PhoneId> labels(frame_count, kNoPhone);
  std::size_t first = 0;  // first phone that may still overlap the current frame
  for (std::size_t k = 0; k < frame_count; ++k) {
    // Both ends from the exact rational rate, so that no error accumulates over long spans.
    const double frame_start = fps.frame_time(static_cast<std::int64_t>(k));
    const double frame_end = fps.frame_time(static_cast<std::int64_t>(k + 1));
    while (first < phones.size() && phones[first].end <= frame_start) ++first;
    double best = 0.0;
    bool covered = false;
    for (std::size_t p = first; p < phones.size() && phones[p].start < frame_end; ++p) {
      const double overlap = std::min(phones[p].end, frame_end) - std::max(phones[p].start, frame_start);
      if (overlap > 0.0 && (!covered || overlap > best + kTieTolerance)) {
        covered = true;
        best = overlap;
        labels[k] = phones[p].phone;
      }
    }
  }
  return labels;
}

std::vector<PhoneId> label_frames(const Alignment& alignment, FrameRate fps) {
  return label_frames(alignment.phones, fps, frame_count_for(alignment.duration, fps));
}

}  // namespace lipmotion::phonetics
