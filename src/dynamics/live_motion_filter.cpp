#include "dynamics/live_motion_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/error.hpp"

namespace lipmotion::dynamics {
namespace {

// The bounds the filter clamps its outputs to (the training range widened) are its own: they are
// read through apply() from a one-frame path placed far beyond them on the side where each
// feature's gain at rest (the sum of its taps) carries it. A feature the filter does not clamp
// there (a gain at rest of zero: its output is the mean) gets no bound.
Eigen::RowVectorXd probe_bound(const MotionFilter& filter, double side) {
  const Eigen::VectorXd gain = filter.taps().rowwise().sum();
  FeatureMatrix far(1, filter.dim());
  Eigen::RowVectorXd unclamped(filter.dim());
  for (Eigen::Index k = 0; k < filter.dim(); ++k) {
    const double offset = std::copysign(1e100 / std::max(std::abs(gain[k]), 1e-100), side * gain[k]);
    far(0, k) = filter.mean()[k] + offset;
    unclamped[k] = filter.mean()[k] + gain[k] * offset;
  }
  Eigen::RowVectorXd bound = filter.apply(far).row(0);
  for (Eigen::Index k = 0; k < filter.dim(); ++k)
    if (bound[k] == unclamped[k]) bound[k] = side * std::numeric_limits<double>::infinity();
  return bound;
}

// Keeps the last past + 1 frames of the inner stream in a ring; each inner frame is filtered as
// soon as it arrives.
class LiveFilteringStream final : public FrameStream {
 public:
  LiveFilteringStream(const LiveMotionFilter& filter, std::unique_ptr<FrameStream> inner)
      : filter_(filter),
        inner_(std::move(inner)),
        size_(filter.past() + 1),
        ring_(static_cast<std::size_t>(size_ * filter.dim())),
        history_(static_cast<std::size_t>(size_)) {}
  void push(phonetics::PhoneId phone) override { inner_->push(phone); }
  void finish() override { inner_->finish(); }
  bool pop(double* out) override {
    if (!inner_->pop(slot(received_))) return false;
    for (std::int64_t j = 0; j < size_; ++j)
      history_[static_cast<std::size_t>(j)] = slot(std::max<std::int64_t>(received_ - size_ + 1 + j, 0));
    ++received_;
    filter_.filter_frame(history_.data(), out);
    return true;
  }
  std::size_t latency() const override { return inner_->latency(); }

 private:
  double* slot(std::int64_t frame) { return ring_.data() + (frame % size_) * filter_.dim(); }

  const LiveMotionFilter filter_;
  std::unique_ptr<FrameStream> inner_;
  std::int64_t size_;
  std::vector<double> ring_;
  std::vector<const double*> history_;
  std::int64_t received_ = 0;
};

}  // namespace

LiveMotionFilter::LiveMotionFilter(const MotionFilter& filter)
    : filter_(filter), low_(probe_bound(filter, -1.0)), high_(probe_bound(filter, 1.0)) {}

void LiveMotionFilter::filter_frame(const double* const* history, double* out) const {
  const Eigen::MatrixXd& taps = filter_.taps();
  const Eigen::RowVectorXd& mean = filter_.mean();
  const int past = filter_.past(), future = filter_.future();
  for (Eigen::Index k = 0; k < taps.rows(); ++k) {
    double sum = 0.0;
    for (int j = -past; j <= future; ++j) sum += taps(k, j + past) * (history[std::min(j, 0) + past][k] - mean[k]);
    out[k] = std::clamp(mean[k] + sum, low_[k], high_[k]);
  }
}

FeatureMatrix LiveMotionFilter::apply(const FeatureMatrix& path) const {
  if (path.cols() != dim()) throw Error("motion filter: the path has another dimension");
  FeatureMatrix out(path.rows(), path.cols());
  std::vector<const double*> history(static_cast<std::size_t>(past() + 1));
  for (Eigen::Index t = 0; t < path.rows(); ++t) {
    for (int j = 0; j <= past(); ++j)
      history[static_cast<std::size_t>(j)] = path.row(std::max<Eigen::Index>(t - past() + j, 0)).data();
    filter_frame(history.data(), out.row(t).data());
  }
  return out;
}

std::unique_ptr<FrameStream> LiveMotionFilter::wrap(std::unique_ptr<FrameStream> inner) const {
  return std::make_unique<LiveFilteringStream>(*this, std::move(inner));
}

}  // namespace lipmotion::dynamics
