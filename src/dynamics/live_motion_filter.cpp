#include "dynamics/live_motion_filter.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/error.hpp"

namespace lipmotion::dynamics {
namespace {

// Keeps the last past + 1 frames of the inner stream in a ring; each inner frame is filtered as
// soon as it arrives, the filter's future inputs the newest frame.
class LiveFilteringStream final : public FrameStream {
 public:
  LiveFilteringStream(const MotionFilter& filter, std::unique_ptr<FrameStream> inner)
      : filter_(filter),
        inner_(std::move(inner)),
        size_(filter.past() + 1),
        ring_(static_cast<std::size_t>(size_ * filter.dim())),
        window_(static_cast<std::size_t>(filter.past() + filter.future() + 1)) {}
  void push(phonetics::PhoneId phone) override { inner_->push(phone); }
  void finish() override { inner_->finish(); }
  bool pop(double* out) override {
    if (!inner_->pop(slot(received_))) return false;
    for (int j = -filter_.past(); j <= filter_.future(); ++j)
      window_[static_cast<std::size_t>(j + filter_.past())] =
          slot(std::clamp<std::int64_t>(received_ + j, 0, received_));
    ++received_;
    filter_.filter_frame(window_.data(), out);
    return true;
  }
  std::size_t latency() const override { return inner_->latency(); }

 private:
  double* slot(std::int64_t frame) { return ring_.data() + (frame % size_) * filter_.dim(); }

  const MotionFilter& filter_;
  std::unique_ptr<FrameStream> inner_;
  std::int64_t size_;
  std::vector<double> ring_;
  std::vector<const double*> window_;
  std::int64_t received_ = 0;
};

}  // namespace

FeatureMatrix LiveMotionFilter::apply(const FeatureMatrix& path) const {
  if (path.cols() != filter_.dim()) throw Error("motion filter: the path has another dimension");
  FeatureMatrix out(path.rows(), path.cols());
  std::vector<const double*> window(static_cast<std::size_t>(filter_.past() + filter_.future() + 1));
  for (Eigen::Index t = 0; t < path.rows(); ++t) {
    for (int j = -filter_.past(); j <= filter_.future(); ++j)
      window[static_cast<std::size_t>(j + filter_.past())] = path.row(std::clamp<Eigen::Index>(t + j, 0, t)).data();
    filter_.filter_frame(window.data(), out.row(t).data());
  }
  return out;
}

std::unique_ptr<FrameStream> LiveMotionFilter::wrap(std::unique_ptr<FrameStream> inner) const {
  return std::make_unique<LiveFilteringStream>(filter_, std::move(inner));
}

}  // namespace lipmotion::dynamics
