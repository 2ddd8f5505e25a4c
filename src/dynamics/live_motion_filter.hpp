// The motion filter (motion_filter.hpp) run live, without waiting for its future taps: frame t
// is the offline filter's frame t of the path as it stands at t, the inputs after t replaced by
// frame t itself (the filter's own rule at a sequence's end: the edge replicated). A live page
// that shows each frame as soon as its phone is known cannot wait the F frames the offline
// filter needs; this form has no latency of its own, and costs some of the filter's motion
// (the future taps see no change coming) and its timing of transitions.
#pragma once

#include <memory>

#include "dynamics/model.hpp"
#include "dynamics/motion_filter.hpp"

namespace lipmotion::dynamics {

class LiveMotionFilter {
 public:
  // The filter must outlive this and every stream it wraps.
  explicit LiveMotionFilter(const MotionFilter& filter) : filter_(filter) {}

  // The path (frames x dim) filtered frame by frame as the stream does: row t from rows 0..t.
  FeatureMatrix apply(const FeatureMatrix& path) const;
  // A stream that filters `inner`'s frames as they come (no latency added).
  std::unique_ptr<FrameStream> wrap(std::unique_ptr<FrameStream> inner) const;

 private:
  const MotionFilter& filter_;
};

}  // namespace lipmotion::dynamics
