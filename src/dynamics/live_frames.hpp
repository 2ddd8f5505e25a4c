// Timed phones in, face frames out as soon as the model has determined them: the phone
// intervals voted into frames (docs/FORMATS.md, "Frame labelling by voting"; FrameVoter), each
// frame's phone pushed into the model's stream, and the frames it releases handed out with their
// phones, in order. What `stream`, the C library's sessions and the live page share.
#pragma once

#include <cstddef>
#include <deque>
#include <memory>
#include <vector>

#include "dynamics/frame_voter.hpp"
#include "dynamics/model.hpp"

namespace lipmotion::dynamics {

class LiveFrames {
 public:
  // The model must outlive this.
  LiveFrames(const DynamicsModel& model, FrameRate fps, Generation generation);
  // The next interval, in time order (Error otherwise, or for a frame that a gap leaves without
  // a phone).
  void add(const phonetics::PhoneInterval& interval);
  // No more intervals: every remaining frame becomes ready.
  void finish();
  // The next ready frame: its phone, and its dim() values into `values`; false when none is ready.
  bool pop(phonetics::PhoneId& phone, double* values);
  std::size_t frames_out() const { return out_; }

 private:
  void push_completed();

  FrameVoter voter_;
  std::unique_ptr<FrameStream> stream_;
  FrameRate fps_;
  std::vector<phonetics::PhoneId> completed_;
  std::deque<phonetics::PhoneId> waiting_;  // phones of frames pushed but not yet out (at most the latency)
  std::size_t pushed_ = 0, out_ = 0;
};

}  // namespace lipmotion::dynamics
