// Timed phones in, face frames out as soon as each is determined: the frame voter (a frame's
// phone is the one covering most of it) feeding a dynamics model's stream, as `stream` does,
// with each frame handed to a callback with its index (frame k shows the face at k / fps).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "dynamics/frame_voter.hpp"
#include "dynamics/model.hpp"

namespace lipmotion::serve {

class LiveFrames {
 public:
  using FrameCallback = std::function<void(std::int64_t index, PhoneId phone, const Eigen::VectorXd& frame)>;
  LiveFrames(const dynamics::DynamicsModel& model, dynamics::Generation generation, FrameRate fps, FrameCallback on_frame);
  // The next phone (starting where the last ended); Error for a phone out of order.
  void add(const PhoneInterval& phone);
  // No more phones: the frames still held back come out.
  void finish();
  std::int64_t frames() const { return frames_; }

 private:
  void drain();
  void emit();

  dynamics::FrameVoter voter_;
  std::unique_ptr<dynamics::FrameStream> stream_;
  FrameCallback on_frame_;
  std::deque<PhoneId> waiting_;  // phones of frames pushed but not yet out (at most the latency)
  std::vector<PhoneId> completed_;
  Eigen::VectorXd frame_;
  std::int64_t frames_ = 0;
};

}  // namespace lipmotion::serve
