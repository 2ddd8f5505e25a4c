#include "dynamics/live_frames.hpp"

#include <fmt/format.h>

#include "core/error.hpp"

namespace lipmotion::dynamics {

LiveFrames::LiveFrames(const DynamicsModel& model, FrameRate fps, Generation generation)
    : voter_(fps), stream_(model.stream(generation)), fps_(fps) {}

void LiveFrames::add(const phonetics::PhoneInterval& interval) {
  voter_.add(interval, completed_);
  push_completed();
}

void LiveFrames::finish() {
  voter_.finish(completed_);
  push_completed();
  stream_->finish();
}

bool LiveFrames::pop(phonetics::PhoneId& phone, double* values) {
  if (waiting_.empty() || !stream_->pop(values)) return false;
  phone = waiting_.front();
  waiting_.pop_front();
  ++out_;
  return true;
}

void LiveFrames::push_completed() {
  for (const phonetics::PhoneId phone : completed_) {
    if (phone == phonetics::kNoPhone) {
      completed_.clear();
      throw Error(fmt::format("frame {} (t = {:.3f} s) has no phone (the labels have a gap there)", pushed_,
                              fps_.frame_time(static_cast<std::int64_t>(pushed_))));
    }
    stream_->push(phone);
    waiting_.push_back(phone);
    ++pushed_;
  }
  completed_.clear();
}

}  // namespace lipmotion::dynamics
