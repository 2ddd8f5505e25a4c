#include "dynamics/motion_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxTaps = 50;  // on either side: two seconds at 25 fps

// The window of feature k around frame t of x − m, with the sequence's edges replicated.
void fill_window(const FeatureMatrix& x, Eigen::Index t, Eigen::Index k, double mean, int past, int future,
                 Eigen::VectorXd& window) {
  const Eigen::Index last = x.rows() - 1;
  for (int j = -past; j <= future; ++j) window[j + past] = x(std::clamp<Eigen::Index>(t + j, 0, last), k) - mean;
}

// The sufficient statistics of one feature's constrained least-squares problem.
struct FeatureSystem {
  explicit FeatureSystem(int taps)
      : r(Eigen::MatrixXd::Zero(taps, taps)),
        q_velocity(Eigen::MatrixXd::Zero(taps, taps)),
        q_acceleration(Eigen::MatrixXd::Zero(taps, taps)),
        c(Eigen::VectorXd::Zero(taps)) {}
  Eigen::MatrixXd r, q_velocity, q_acceleration;                             // Σ w w', Σ Δw Δw', Σ Δ²w Δ²w'
  Eigen::VectorXd c;                                                         // Σ w (y − m)
  double real_velocity = 0.0, real_acceleration = 0.0, real_variance = 0.0;  // Σ (Δy)², Σ (Δ²y)², Σ (u − m)²
};

FeatureSystem accumulate(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                         std::span<const FeatureMatrix> spread, Eigen::Index k, double mean, int past, int future) {
  const int taps = past + future + 1;
  FeatureSystem system(taps);
  Eigen::VectorXd window(taps), previous(taps), step(taps), previous_step(taps), bend(taps);
  for (std::size_t s = 0; s < paths.size(); ++s) {
    const FeatureMatrix& x = paths[s];
    const FeatureMatrix& y = real[s];
    system.real_variance += (spread[s].col(k).array() - mean).square().sum();
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      fill_window(x, t, k, mean, past, future, window);
      system.r.noalias() += window * window.transpose();
      system.c += window * (y(t, k) - mean);
      if (t > 0) {
        step = window - previous;
        system.q_velocity.noalias() += step * step.transpose();
        const double dy = y(t, k) - y(t - 1, k);
        system.real_velocity += dy * dy;
      }
      if (t > 1) {
        bend = step - previous_step;
        system.q_acceleration.noalias() += bend * bend.transpose();
        const double ddy = y(t, k) - 2.0 * y(t - 1, k) + y(t - 2, k);
        system.real_acceleration += ddy * ddy;
      }
      previous = window;
      previous_step = step;
    }
  }
  return system;
}

// The dual of the problem in the basis where R = I (R = LL', A_i = L^{-1} Q_i L^{-T},
// b = L^{-1} c): for multipliers μ, M = I − μ_v A_v − μ_a A_a, z = M^{-1} b, and the dual
// D(μ) = −b'z + μ't (up to a constant) is concave, with gradient t_i − z'A_i z (the constraint's
// shortfall: positive while the filter moves less than its target).
class Dual {
 public:
  Dual(const std::array<Eigen::MatrixXd, 2>& a, const Eigen::VectorXd& b, const Eigen::Vector2d& targets,
       double curvature)
      : a_(a),
        b_(b),
        targets_(targets),
        curvature_(curvature),
        identity_(Eigen::MatrixXd::Identity(b.size(), b.size())) {}

  // The largest μ_v for this μ_a ≤ 0 that keeps M ≥ curvature · I, from the largest eigenvalue λ
  // of A_v x = λ C x with C = (1 − curvature) I − μ_a A_a (positive definite for μ_a ≤ 0 and a
  // curvature below 1): 1/λ, or no limit when A_v has no positive eigenvalue.
  double velocity_limit(double mu_acceleration) const {
    const Eigen::MatrixXd rest = (1.0 - curvature_) * identity_ - mu_acceleration * a_[1];
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> pencil(a_[0], rest, Eigen::EigenvaluesOnly);
    const double largest = pencil.eigenvalues().maxCoeff();
    return largest > 0.0 ? 1.0 / largest : std::numeric_limits<double>::max();
  }
  // The taps z(μ) in the whitened basis and the shortfall of constraint `which` at μ.
  double shortfall(const Eigen::Vector2d& mu, int which) {
    llt_.compute(identity_ - mu[0] * a_[0] - mu[1] * a_[1]);
    z_ = llt_.solve(b_);
    return targets_[which] - z_.dot(a_[which] * z_);
  }
  const Eigen::VectorXd& z() const { return z_; }

 private:
  const std::array<Eigen::MatrixXd, 2>& a_;
  const Eigen::VectorXd& b_;
  Eigen::Vector2d targets_;
  double curvature_;
  Eigen::MatrixXd identity_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd z_;
};

// The root of a nonincreasing f on (−∞, high], or high itself when f(high) ≥ 0 (the constraint
// cannot be met there): a bracket grown downwards, then bisection to a relative 10^{-13}. It
// returns the end where f ≥ 0, so a constraint is never overshot.
template <typename F>
double decreasing_root(F&& f, double high) {
  if (f(high) >= 0.0) return high;
  double width = std::max(1.0, std::abs(high)), low = high - width;
  for (int grow = 0; grow < 200 && f(low) < 0.0; ++grow) {
    high = low;
    width *= 2.0;
    low = high - width;
  }
  for (int halving = 0; halving < 200 && high - low > 1e-13 * std::max(1.0, std::abs(low) + std::abs(high));
       ++halving) {
    const double middle = 0.5 * (low + high);
    (f(middle) >= 0.0 ? low : high) = middle;
  }
  return low;
}

// At most a thousandfold gain on any direction of the path (M ≥ kMinimumCurvature · I): where
// even that cannot meet the targets (a path that hardly moves), the filter gets as near as it can.
constexpr double kMinimumCurvature = 1e-3;

// One feature's problem in the basis where R = I (R = LL', A_i = L^{-1} Q_i L^{-T}, b = L^{-1} c).
struct WhitenedSystem {
  explicit WhitenedSystem(const FeatureSystem& system) {
    const Eigen::Index n = system.c.size();
    // A ridge of a millionth of the mean diagonal keeps R invertible on constant paths.
    const double ridge = 1e-6 * std::max(system.r.trace() / static_cast<double>(n), 1e-300);
    const Eigen::LLT<Eigen::MatrixXd> llt(system.r + ridge * Eigen::MatrixXd::Identity(n, n));
    l_inverse = llt.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
    a = {l_inverse * system.q_velocity * l_inverse.transpose(),
         l_inverse * system.q_acceleration * l_inverse.transpose()};
    b = l_inverse * system.c;
  }
  Eigen::MatrixXd l_inverse;
  std::array<Eigen::MatrixXd, 2> a;
  Eigen::VectorXd b;
};

// Maximises the concave dual over μ_v for each μ_a (the velocity constraint's root) and over
// μ_a ≤ 0 (acceleration as an upper bound: penalised, never boosted beyond what the velocity
// target brings), keeping M ≥ curvature · I; the taps in the whitened basis.
Eigen::VectorXd motion_constrained(const WhitenedSystem& whitened, double target_velocity, double target_acceleration,
                                   double curvature) {
  Dual dual(whitened.a, whitened.b, Eigen::Vector2d(target_velocity, target_acceleration), curvature);
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  if (whitened.a[0].trace() > 0.0 && whitened.b.squaredNorm() > 0.0) {
    const auto velocity_root = [&](double mu_acceleration) {
      return decreasing_root(
          [&](double mu_velocity) {
            return dual.shortfall({mu_velocity, mu_acceleration}, 0);
          },
          dual.velocity_limit(mu_acceleration));
    };
    mu[1] = decreasing_root(
        [&](double mu_acceleration) {
          return dual.shortfall({velocity_root(mu_acceleration), mu_acceleration}, 1);
        },
        0.0);
    mu[0] = velocity_root(mu[1]);
  }
  dual.shortfall(mu, 0);
  return dual.z();
}

// The variance bound h'Rh ≥ t_g with its multiplier μ_g ≥ 0 adds −μ_g I to M in the whitened
// basis, so M = (1/s)(I − sμ_v A_v − sμ_a A_a) with s = 1/(1 − μ_g) ≥ 1: the taps are a gain s
// times the motion-constrained taps for the targets t/s² (and curvature κs, so that M ≥ κI
// still). The dual's gradient in μ_g, the variance's shortfall, is nonincreasing in μ_g and so
// in s: s = 1 where the motion constraints already give the variance, else the root of the
// shortfall by bisection, returning the end where the bound holds (or the largest gain the cap
// allows).
Eigen::VectorXd constrained_taps(const FeatureSystem& system, double target_velocity, double target_acceleration,
                                 double target_variance) {
  const WhitenedSystem whitened(system);
  const auto taps_at = [&](double gain) -> Eigen::VectorXd {
    return gain * (whitened.l_inverse.transpose() * motion_constrained(whitened, target_velocity / (gain * gain),
                                                                       target_acceleration / (gain * gain),
                                                                       kMinimumCurvature * gain));
  };
  const auto variance_shortfall = [&](double gain) {
    const Eigen::VectorXd h = taps_at(gain);
    return target_variance - h.dot(system.r * h);
  };
  if (target_variance <= 0.0 || variance_shortfall(1.0) <= 0.0) return taps_at(1.0);
  const double largest = 0.5 / kMinimumCurvature;
  double low = 1.0, high = 2.0;
  while (high < largest && variance_shortfall(high) > 0.0) {
    low = high;
    high = std::min(2.0 * high, largest);
  }
  if (variance_shortfall(high) > 0.0) return taps_at(high);
  for (int halving = 0; halving < 100 && high - low > 1e-12 * high; ++halving) {
    const double middle = 0.5 * (low + high);
    (variance_shortfall(middle) > 0.0 ? low : high) = middle;
  }
  return taps_at(high);
}

}  // namespace

void MotionFilterOptions::validate() const {
  if (past < 0 || past > kMaxTaps) throw UsageError("--motion-filter-past must lie in [0, 50] frames");
  if (future < 0 || future > kMaxTaps) throw UsageError("--motion-filter-future must lie in [0, 50] frames");
  if (!(velocity_target > 0.0 && velocity_target <= 3.0)) throw UsageError("--motion-velocity must lie in (0, 3]");
  if (!(acceleration_target > 0.0 && acceleration_target <= 3.0))
    throw UsageError("--motion-acceleration must lie in (0, 3]");
  if (!(variance_target >= 0.0 && variance_target <= 3.0)) throw UsageError("--motion-variance must lie in [0, 3]");
}

MotionFilter MotionFilter::fit(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                               const MotionFilterOptions& options, std::span<const FeatureMatrix> spread) {
  options.validate();
  if (paths.empty() || paths.size() != real.size()) throw Error("motion filter: no pairs of paths and tracks");
  if (spread.empty()) spread = real;
  if (spread.size() != real.size()) throw Error("motion filter: not one spread track per pair");
  const Eigen::Index d = real.front().cols();
  MotionFilter filter;
  filter.past_ = options.past;
  filter.future_ = options.future;
  filter.taps_.resize(d, options.past + options.future + 1);
  filter.mean_ = Eigen::RowVectorXd::Zero(d);
  double frames = 0.0;
  for (std::size_t s = 0; s < real.size(); ++s) {
    if (paths[s].rows() != real[s].rows() || paths[s].cols() != d || real[s].cols() != d ||
        spread[s].rows() != real[s].rows() || spread[s].cols() != d)
      throw Error("motion filter: a path and its track differ in shape");
    filter.mean_ += real[s].colwise().sum();
    frames += static_cast<double>(real[s].rows());
  }
  filter.mean_ /= frames;
  filter.bounds_ = OutputBounds::of_tracks(real.size(), [&](std::size_t s) -> const FeatureMatrix& { return real[s]; });
  for (Eigen::Index k = 0; k < d; ++k) {
    const FeatureSystem system = accumulate(paths, real, spread, k, filter.mean_[k], options.past, options.future);
    const Eigen::VectorXd taps =
        constrained_taps(system, options.velocity_target * options.velocity_target * system.real_velocity,
                         options.acceleration_target * options.acceleration_target * system.real_acceleration,
                         options.variance_target * options.variance_target * system.real_variance);
    if (!taps.allFinite()) throw Error("motion filter: the taps of feature y" + std::to_string(k) + " are not finite");
    filter.taps_.row(k) = taps.transpose();
  }
  return filter;
}

void MotionFilter::filter_frame(const double* const* window, double* out) const {
  const Eigen::Index taps = taps_.cols();
  for (Eigen::Index k = 0; k < taps_.rows(); ++k) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < taps; ++j) sum += taps_(k, j) * (window[j][k] - mean_[k]);
    out[k] = std::clamp(mean_[k] + sum, bounds_.low[k], bounds_.high[k]);
  }
}

FeatureMatrix MotionFilter::apply(const FeatureMatrix& path, FilterTiming timing) const {
  if (path.cols() != dim()) throw Error("motion filter: the path has another dimension");
  FeatureMatrix out(path.rows(), path.cols());
  std::vector<const double*> window(static_cast<std::size_t>(taps_.cols()));
  const auto row = [&](std::int64_t i) { return path.row(static_cast<Eigen::Index>(i)).data(); };
  for (Eigen::Index t = 0; t < path.rows(); ++t)
    filter_at(t, 0, timing == FilterTiming::live ? t : path.rows() - 1, row, window.data(), out.row(t).data());
  return out;
}

// Keeps the inner stream's last frames in a ring. Offline, frame e is ready once frame e + future
// has arrived, or once the inner stream is finished and drained (the last frame is then
// replicated, as apply() does); live, each inner frame is filtered as soon as it arrives, the
// filter's future inputs the newest frame.
class FilteringStream final : public FrameStream {
 public:
  FilteringStream(const MotionFilter& filter, std::unique_ptr<FrameStream> inner, FilterTiming timing)
      : filter_(filter),
        inner_(std::move(inner)),
        wait_(timing == FilterTiming::live ? 0 : filter.future()),
        size_(filter.past() + wait_ + 1),
        ring_(static_cast<std::size_t>(size_ * filter.dim())),
        window_(static_cast<std::size_t>(filter.past() + filter.future() + 1)) {}
  void push(phonetics::PhoneId phone) override { inner_->push(phone); }
  void finish() override {
    inner_->finish();
    finished_ = true;
  }
  bool pop(double* out) override {
    while (received_ <= emitted_ + wait_ && inner_->pop(slot(received_))) ++received_;
    const bool ready = received_ > emitted_ + wait_ || (finished_ && emitted_ < received_);
    if (!ready) return false;
    filter_.filter_at(
        emitted_, 0, received_ - 1, [this](std::int64_t i) { return slot(i); }, window_.data(), out);
    ++emitted_;
    return true;
  }
  std::size_t latency() const override { return inner_->latency() + static_cast<std::size_t>(wait_); }

 private:
  double* slot(std::int64_t frame) { return ring_.data() + (frame % size_) * filter_.dim(); }

  const MotionFilter& filter_;
  std::unique_ptr<FrameStream> inner_;
  std::int64_t wait_;  // frames after a frame that it waits for
  std::int64_t size_;
  std::vector<double> ring_;
  std::vector<const double*> window_;
  std::int64_t received_ = 0, emitted_ = 0;
  bool finished_ = false;
};

std::unique_ptr<FrameStream> MotionFilter::wrap(std::unique_ptr<FrameStream> inner, FilterTiming timing) const {
  return std::make_unique<FilteringStream>(*this, std::move(inner), timing);
}

nlohmann::json MotionFilter::to_json() const {
  nlohmann::json json;
  json["past"] = past_;
  json["future"] = future_;
  json["mean"] = vector_to_json(mean_.transpose());
  bounds_.write(json);
  json["taps"] = matrix_to_json(taps_);
  return json;
}

MotionFilter MotionFilter::from_json(const nlohmann::json& json, Eigen::Index dim, const fs::path& source) {
  if (!json.is_object()) throw Error("\"motion_filter\" is not an object", source);
  MotionFilter filter;
  for (auto [key, field] : {std::pair{"past", &filter.past_}, std::pair{"future", &filter.future_}}) {
    const auto value = json.find(key);
    if (value == json.end() || !value->is_number_integer() || value->get<std::int64_t>() < 0 ||
        value->get<std::int64_t>() > kMaxTaps)
      throw Error(std::string("\"motion_filter\": \"") + key + "\" must be an integer in [0, 50]", source);
    *field = value->get<int>();
  }
  filter.mean_ = vector_from_json(json.value("mean", nlohmann::json()), dim, "motion_filter mean", source).transpose();
  filter.bounds_ = OutputBounds::read(json, dim, "motion_filter", source);
  filter.taps_ = matrix_from_json(json.value("taps", nlohmann::json()), dim, filter.past_ + filter.future_ + 1,
                                  "motion_filter taps", source);
  return filter;
}

}  // namespace lipmotion::dynamics
