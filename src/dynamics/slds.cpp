#include "dynamics/slds.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "dynamics/dpds.hpp"
#include "dynamics/regression.hpp"

namespace lipmotion::dynamics {
namespace {

constexpr int kPhones = static_cast<int>(phonetics::kPhoneCount);

// Filtered and smoothed moments of one track, per frame and dimension.
struct Posterior {
  FeatureMatrix predicted_mean, predicted_var, mean, var;
};

// The Kalman filter; returns log p(y_1..T). Joseph form: P = (1-K)^2 P- + K^2 R, which stays
// positive whatever the rounding.
double filter(const LinearChain& c, const track::Track& track, std::span<const phonetics::PhoneId> phones,
              Posterior& post) {
  const Eigen::Index frames = track.features.rows(), d = c.dim;
  for (FeatureMatrix* m : {&post.predicted_mean, &post.predicted_var, &post.mean, &post.var}) m->resize(frames, d);
  double log_likelihood = 0.0;
  for (Eigen::Index t = 0; t < frames; ++t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    for (Eigen::Index k = 0; k < d; ++k) {
      const double mp = t == 0 ? c.mu(p, k) : c.a(p, k) * post.mean(t - 1, k) + c.nu(p, k);
      const double pp = t == 0 ? c.initial_var(p, k) : c.a(p, k) * c.a(p, k) * post.var(t - 1, k) + c.process_var(p, k);
      const double r = c.output_var(p, k);
      const double s = pp + r;
      const double gain = pp / s;
      const double innovation = track.features(t, k) - mp;
      post.predicted_mean(t, k) = mp;
      post.predicted_var(t, k) = pp;
      post.mean(t, k) = mp + gain * innovation;
      post.var(t, k) = (1.0 - gain) * (1.0 - gain) * pp + gain * gain * r;
      log_likelihood += -0.5 * (kLog2Pi + std::log(s) + innovation * innovation / s);
    }
  }
  return log_likelihood;
}

// Expected sufficient statistics for the M-step, per phone and dimension.
struct Statistics {
  explicit Statistics(Eigen::Index d) {
    for (PhoneMatrix* m : {&n, &sc, &sp, &scc, &spp, &scp, &output_sq, &output_n, &first, &first_sq, &first_n})
      *m = PhoneMatrix::Zero(kPhones, d);
  }
  void add(const Statistics& o) {
    for (auto [mine, theirs] : {std::pair{&n, &o.n},
                                {&sc, &o.sc},
                                {&sp, &o.sp},
                                {&scc, &o.scc},
                                {&spp, &o.spp},
                                {&scp, &o.scp},
                                {&output_sq, &o.output_sq},
                                {&output_n, &o.output_n},
                                {&first, &o.first},
                                {&first_sq, &o.first_sq},
                                {&first_n, &o.first_n}})
      *mine += *theirs;
  }
  // Transitions into phone p: counts, E[x_t], E[x_{t-1}], E[x_t^2], E[x_{t-1}^2], E[x_t x_{t-1}].
  PhoneMatrix n, sc, sp, scc, spp, scp;
  PhoneMatrix output_sq, output_n;       // E[(y_t - x_t)^2] per phone of frame t
  PhoneMatrix first, first_sq, first_n;  // E[x_1], E[x_1^2] per first phone
};

// The RTS smoother over a filtered track, adding its expected statistics.
void smooth(const LinearChain& c, const track::Track& track, std::span<const phonetics::PhoneId> phones,
            Posterior& post, Statistics& s) {
  const Eigen::Index frames = track.features.rows(), d = c.dim;
  // post.mean/var become the smoothed moments in place, from the end backwards.
  Eigen::RowVectorXd cross(d);  // Cov(x_{t+1}, x_t | all)
  for (Eigen::Index t = frames - 1; t >= 0; --t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    if (t + 1 < frames) {
      const phonetics::PhoneId next = phones[static_cast<std::size_t>(t + 1)];
      for (Eigen::Index k = 0; k < d; ++k) {
        const double j = post.var(t, k) * c.a(next, k) / post.predicted_var(t + 1, k);
        const double smoothed_next_mean = post.mean(t + 1, k), smoothed_next_var = post.var(t + 1, k);
        post.mean(t, k) += j * (smoothed_next_mean - post.predicted_mean(t + 1, k));
        post.var(t, k) = std::max(0.0, post.var(t, k) + j * j * (smoothed_next_var - post.predicted_var(t + 1, k)));
        cross[k] = j * smoothed_next_var;
        // Transition t -> t + 1 into phone `next`.
        const double en = smoothed_next_mean, ep = post.mean(t, k);
        s.n(next, k) += 1.0;
        s.sc(next, k) += en;
        s.sp(next, k) += ep;
        s.scc(next, k) += en * en + smoothed_next_var;
        s.spp(next, k) += ep * ep + post.var(t, k);
        s.scp(next, k) += en * ep + cross[k];
      }
    }
    for (Eigen::Index k = 0; k < d; ++k) {
      const double e = track.features(t, k) - post.mean(t, k);
      s.output_sq(p, k) += e * e + post.var(t, k);
      s.output_n(p, k) += 1.0;
    }
  }
  const phonetics::PhoneId first = phones.front();
  for (Eigen::Index k = 0; k < d; ++k) {
    s.first(first, k) += post.mean(0, k);
    s.first_sq(first, k) += post.mean(0, k) * post.mean(0, k) + post.var(0, k);
    s.first_n(first, k) += 1.0;
  }
}

}  // namespace

void SldsModel::fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) {
  per_phone_output_ = options.per_phone_output_noise.value_or(true);
  const Eigen::VectorXd floor = variance_floor(tracks, options.variance_floor);
  const Eigen::Index d = dim_;
  chain_.reset(d);
  // Start: the observations' own regression (as if there were no output noise), with its
  // residual variance shared equally between process and output noise.
  PhoneMatrix residual_var;
  TransitionMoments(tracks, d).regress(kMaxTransition, floor, chain_.a, chain_.nu, residual_var);
  chain_.process_var = (0.5 * residual_var).cwiseMax(floor.transpose().replicate(kPhones, 1));
  chain_.output_var = chain_.process_var;
  PhoneMoments first(d);
  for (const track::Track& track : tracks) first.add(track.phones.front(), track.features.row(0));
  PhoneMatrix first_var;
  first.estimate(parents_, floor, chain_.mu, first_var);
  chain_.initial_var = first_var.cwiseMax(floor.transpose().replicate(kPhones, 1));

  const TrackChunks chunks(tracks.size());
  std::vector<Posterior> posteriors(chunks.count());
  history_.clear();
  double frames = 0.0;
  for (const track::Track& track : tracks) frames += static_cast<double>(track.frames());
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    std::vector<Statistics> parts(chunks.count(), Statistics(d));
    std::vector<double> log_likelihoods(chunks.count(), 0.0);
    chunks.run(options.threads, [&](std::size_t c, std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        log_likelihoods[c] += filter(chain_, tracks[i], tracks[i].phones, posteriors[c]);
        smooth(chain_, tracks[i], tracks[i].phones, posteriors[c], parts[c]);
      }
    });
    Statistics s(d);
    double log_likelihood = 0.0;
    for (std::size_t c = 0; c < chunks.count(); ++c) {
      s.add(parts[c]);
      log_likelihood += log_likelihoods[c];
    }
    history_.push_back(log_likelihood);
    const std::size_t done = history_.size();
    if (done >= 2 && (history_[done - 1] - history_[done - 2]) / frames < options.tolerance) break;

    // M-step. Transitions: least squares in expectation, slope clamped (exact constrained max).
    for (int p = 0; p < kPhones; ++p) {
      if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
      for (Eigen::Index k = 0; k < d; ++k) {
        const double n = s.n(p, k);
        if (n == 0.0) continue;
        const double cov = s.scp(p, k) - s.sc(p, k) * s.sp(p, k) / n;
        const double var_prev = s.spp(p, k) - s.sp(p, k) * s.sp(p, k) / n;
        const double a = var_prev > 0.0 ? std::clamp(cov / var_prev, -kMaxTransition, kMaxTransition) : 0.0;
        const double nu = (s.sc(p, k) - a * s.sp(p, k)) / n;
        const double q = (s.scc(p, k) - 2 * a * s.scp(p, k) - 2 * nu * s.sc(p, k) + a * a * s.spp(p, k) +
                          2 * a * nu * s.sp(p, k) + nu * nu * n) /
                         n;
        chain_.a(p, k) = a;
        chain_.nu(p, k) = nu;
        chain_.process_var(p, k) = std::max(floor[k], q);
      }
    }
    // Output noise per phone, or shared.
    const Eigen::RowVectorXd shared_r =
        (s.output_sq.colwise().sum().cwiseQuotient(s.output_n.colwise().sum())).cwiseMax(floor.transpose());
    for (int p = 0; p < kPhones; ++p) {
      const bool own = per_phone_output_ && s.output_n(p, 0) > 0.0;
      chain_.output_var.row(p) =
          own ? Eigen::RowVectorXd(s.output_sq.row(p).cwiseQuotient(s.output_n.row(p)).cwiseMax(floor.transpose()))
              : shared_r;
    }
    // First states: per phone mean; variance per phone, or tied over the phones that start
    // fewer than min_first_frames tracks.
    Eigen::RowVectorXd tied_sq = Eigen::RowVectorXd::Zero(d), tied_n = Eigen::RowVectorXd::Zero(d);
    for (int p = 0; p < kPhones; ++p) {
      if (s.first_n(p, 0) == 0.0) continue;
      chain_.mu.row(p) = s.first.row(p).cwiseQuotient(s.first_n.row(p));
      const Eigen::RowVectorXd spread = s.first_sq.row(p) - s.first.row(p).cwiseProduct(chain_.mu.row(p));
      if (s.first_n(p, 0) >= static_cast<double>(options.min_first_frames))
        chain_.initial_var.row(p) = spread.cwiseQuotient(s.first_n.row(p)).cwiseMax(floor.transpose());
      else {
        tied_sq += spread;
        tied_n += s.first_n.row(p);
      }
    }
    if (tied_n[0] > 0.0) {
      const Eigen::RowVectorXd tied = tied_sq.cwiseQuotient(tied_n).cwiseMax(floor.transpose());
      for (int p = 0; p < kPhones; ++p)
        if (s.first_n(p, 0) < static_cast<double>(options.min_first_frames)) chain_.initial_var.row(p) = tied;
    }
  }
  info("slds: {} EM iterations, log-likelihood per frame {:.6f}", history_.size(), history_.back() / frames);
  // A phone that starts few training tracks has its first state pooled with its frames in all
  // contexts (its steady state nu / (1 - a) can lie far outside the faces when a is near 1).
  PhoneMoments all(d);
  for (const track::Track& track : tracks)
    for (std::size_t t = 0; t < track.frames(); ++t)
      all.add(track.phones[t], track.features.row(static_cast<Eigen::Index>(t)));
  PhoneMatrix pooled_mean, pooled_var;
  pooled_first_frames(first, all, parents_, options.min_first_frames, floor, pooled_mean, pooled_var);
  for (int p = 0; p < kPhones; ++p)
    if (is_fitted(parents_, static_cast<phonetics::PhoneId>(p)) &&
        first.count[p] < static_cast<double>(options.min_first_frames)) {
      chain_.mu.row(p) = pooled_mean.row(p);
      chain_.initial_var.row(p) = pooled_var.row(p);
    }
  for (PhoneMatrix* table :
       {&chain_.a, &chain_.nu, &chain_.process_var, &chain_.output_var, &chain_.mu, &chain_.initial_var})
    fill_backed_off_rows(*table, parents_);
  chain_.first_output_var = chain_.output_var;
}

double SldsModel::log_likelihood(const track::Track& track) const {
  check_track(track);
  const std::vector<phonetics::PhoneId> phones = resolve(track.phones);
  Posterior post;
  return filter(chain_, track, phones, post) / static_cast<double>(phones.size());
}

void SldsModel::write_parameters(nlohmann::json& json) const {
  json["output_noise"] = per_phone_output_ ? "per_phone" : "shared";
  nlohmann::json phones = nlohmann::json::object();
  write_tables(phones,
               {{"a", &chain_.a},
                {"nu", &chain_.nu},
                {"process_variance", &chain_.process_var},
                {"output_variance", &chain_.output_var},
                {"mu", &chain_.mu},
                {"first_variance", &chain_.initial_var}},
               parents_);
  json["phones"] = phones;
}

void SldsModel::read_parameters(const nlohmann::json& json, const std::filesystem::path& source) {
  per_phone_output_ = read_choice(json, "output_noise", {"shared", "per_phone"}, source) == "per_phone";
  chain_.reset(dim_);
  read_tables(require_object(json, "phones", source),
              {{"a", &chain_.a},
               {"nu", &chain_.nu},
               {"process_variance", &chain_.process_var, true},
               {"output_variance", &chain_.output_var, true},
               {"mu", &chain_.mu},
               {"first_variance", &chain_.initial_var, true}},
              dim_, parents_, source);
  if ((chain_.a.array().abs() >= 1.0).any()) throw Error("a transition coefficient has |a| >= 1 (unstable)", source);
  chain_.first_output_var = chain_.output_var;
}

}  // namespace lipmotion::dynamics
