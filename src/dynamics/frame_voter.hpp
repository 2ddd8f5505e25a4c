// Frame labelling by voting (docs/FORMATS.md, "Frame labelling by voting"), incrementally: phone
// intervals arrive in time order and each frame's phone is final as soon as an interval reaches
// the frame's end (no later interval can overlap it). The same labels as label_frames on the whole list.
#pragma once

#include <cstddef>
#include <vector>

#include "core/frame_rate.hpp"
#include "phonetics/alignment.hpp"

namespace lipmotion::dynamics {

class FrameVoter {
 public:
  explicit FrameVoter(FrameRate fps) : fps_(fps) {}
  // The next interval (start >= the previous end, end > start; Error otherwise). Appends the
  // phones of the frames it completes (kNoPhone for a frame that only a gap covered).
  void add(const phonetics::PhoneInterval& interval, std::vector<phonetics::PhoneId>& completed);
  // No more intervals: completes the frames that start before the last end.
  void finish(std::vector<phonetics::PhoneId>& completed);

 private:
  void complete(std::vector<phonetics::PhoneId>& completed);
  FrameRate fps_;
  std::size_t next_ = 0;
  double last_end_ = 0.0;
  bool covered_ = false;
  double best_ = 0.0;
  phonetics::PhoneId phone_ = phonetics::kNoPhone;
};

}  // namespace lipmotion::dynamics
