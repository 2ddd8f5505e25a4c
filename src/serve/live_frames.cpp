#include "serve/live_frames.hpp"

#include "core/error.hpp"

namespace lipmotion::serve {

LiveFrames::LiveFrames(const dynamics::DynamicsModel& model, dynamics::Generation generation, FrameRate fps,
                       FrameCallback on_frame)
    : voter_(fps), stream_(model.stream(generation)), on_frame_(std::move(on_frame)), frame_(model.dim()) {}

void LiveFrames::add(const PhoneInterval& phone) {
  voter_.add(phone, completed_);
  drain();
}

void LiveFrames::finish() {
  voter_.finish(completed_);
  drain();
  stream_->finish();
  emit();
}

void LiveFrames::drain() {
  for (const PhoneId phone : completed_) {
    // A gap between phones (none in what the recogniser and eSpeak give) is silence.
    const PhoneId shown = phone == kNoPhone ? kSilence : phone;
    stream_->push(shown);
    waiting_.push_back(shown);
    emit();
  }
  completed_.clear();
}

void LiveFrames::emit() {
  while (!waiting_.empty() && stream_->pop(frame_.data())) {
    on_frame_(frames_++, waiting_.front(), frame_);
    waiting_.pop_front();
  }
}

}  // namespace lipmotion::serve
