#include "dynamics/dpds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <LBFGS.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "core/error.hpp"
#include "core/log.hpp"
#include "dynamics/regression.hpp"

namespace lipmotion::dynamics {
namespace {

constexpr int kPhones = static_cast<int>(phonetics::kPhoneCount);
// Unknowns per dimension: mu_p (index p) and nu_p (index kPhones + p).
constexpr int kUnknowns = 2 * kPhones;

}  // namespace

// The normal equations of eq. 1 in (mu, nu) for all dimensions at once: x_t = g_t . theta with
// g_1 = e_mu(p1), g_t = a_pt g_{t-1} + e_nu(pt) (per dimension), so sum_t w_t g_t g_t^T and
// sum_t w_t y_t g_t over t >= 2; the first frames' terms are diagonal and added in solve().
struct DpdsObjective::NormalEquations {
  explicit NormalEquations(Eigen::Index d)
      : dim(d),
        h(static_cast<std::size_t>(kUnknowns * kUnknowns * d), 0.0),
        b(static_cast<std::size_t>(kUnknowns * d), 0.0) {}
  void add(const NormalEquations& other) {
    for (std::size_t i = 0; i < h.size(); ++i) h[i] += other.h[i];
    for (std::size_t i = 0; i < b.size(); ++i) b[i] += other.b[i];
  }
  double* h_at(int p, int q) { return &h[static_cast<std::size_t>((p * kUnknowns + q) * dim)]; }
  const double* h_at(int p, int q) const { return &h[static_cast<std::size_t>((p * kUnknowns + q) * dim)]; }
  Eigen::Index dim;
  std::vector<double> h;  // upper triangle (p <= q), dimension fastest
  std::vector<double> b;
};

// Sums of squared residuals: first frames per phone, later frames per phone.
struct DpdsObjective::Residuals {
  explicit Residuals(Eigen::Index d)
      : first_sq(PhoneMatrix::Zero(kPhones, d)), rest_sq(PhoneMatrix::Zero(kPhones, d)) {}
  void add(const Residuals& other) {
    first_sq += other.first_sq;
    rest_sq += other.rest_sq;
  }
  PhoneMatrix first_sq, rest_sq;
};

DpdsObjective::DpdsObjective(std::span<const track::Track> tracks, const Parents& parents, const FitOptions& options)
    : chunks_(tracks.size()),
      parents_(parents),
      per_phone_output_(options.per_phone_output_noise.value_or(false)),
      floor_(variance_floor(tracks, options.variance_floor)),
      min_first_frames_(options.min_first_frames),
      threads_(options.threads),
      regularisation_(options.regularisation) {
  const Eigen::Index d = tracks.front().dim();
  std::size_t total = 0;
  for (const track::Track& track : tracks) total += track.frames();
  if (total == tracks.size()) throw Error("every training track has a single frame: nothing to learn dynamics from");
  y_.resize(static_cast<Eigen::Index>(total), d);
  phones_.reserve(total);
  first_sum_ = PhoneMatrix::Zero(kPhones, d);
  for (const track::Track& track : tracks) {
    starts_.push_back(phones_.size());
    y_.middleRows(static_cast<Eigen::Index>(phones_.size()), track.features.rows()) = track.features;
    phones_.insert(phones_.end(), track.phones.begin(), track.phones.end());
    first_count_[track.phones.front()] += 1.0;
    for (std::size_t t = 1; t < track.frames(); ++t) rest_count_[track.phones[t]] += 1.0;
    first_sum_.row(track.phones.front()) += track.features.row(0);
  }
  starts_.push_back(total);
  // The prior's centre and spread: the hmm model's Gaussian of each phone's frames.
  PhoneMoments moments(d);
  for (std::size_t t = 0; t < total; ++t) moments.add(phones_[t], y_.row(static_cast<Eigen::Index>(t)));
  PhoneMatrix variance;
  moments.estimate(parents_, floor_, prior_mean_, variance);
  prior_precision_ = PhoneMatrix::Zero(kPhones, d);
  for (int p = 0; p < kPhones; ++p)
    if (moments.count[static_cast<std::size_t>(p)] > 0.0)
      prior_precision_.row(p) = regularisation_ * variance.row(p).cwiseInverse();
}

void DpdsObjective::initial_variances(DpdsParameters& parameters) const {
  const Eigen::RowVectorXd mean = y_.colwise().mean();
  const Eigen::RowVectorXd variance =
      ((y_.rowwise() - mean).array().square().colwise().mean()).matrix().cwiseMax(floor_.transpose());
  parameters.first_var = variance.replicate(kPhones, 1);
  parameters.output_var = variance.replicate(kPhones, 1);
}

void DpdsObjective::accumulate(const PhoneMatrix& a, const PhoneMatrix& weights, NormalEquations& total) const {
  const Eigen::Index d = dim();
  std::vector<NormalEquations> parts(chunks_.count(), NormalEquations(d));
  chunks_.run(threads_, [&](std::size_t c, std::size_t begin, std::size_t end) {
    NormalEquations& eq = parts[c];
    std::array<int, kUnknowns> slot_of;
    std::vector<int> unknown_of;  // the unknown each active slot stands for
    unknown_of.reserve(kUnknowns);
    std::vector<double> g(static_cast<std::size_t>(kUnknowns * d));
    std::vector<double> weighted(static_cast<std::size_t>(d));
    for (std::size_t s = begin; s < end; ++s) {
      slot_of.fill(-1);
      unknown_of.clear();
      const std::size_t t0 = starts_[s];
      slot_of[phones_[t0]] = 0;
      unknown_of.push_back(phones_[t0]);
      std::fill_n(g.begin(), d, 1.0);
      for (std::size_t t = t0 + 1; t < starts_[s + 1]; ++t) {
        const phonetics::PhoneId n = phones_[t];
        const double* an = a.row(n).data();
        const double* wn = weights.row(n).data();
        const double* yt = y_.row(static_cast<Eigen::Index>(t)).data();
        for (std::size_t j = 0; j < unknown_of.size(); ++j) {
          double* gj = &g[j * static_cast<std::size_t>(d)];
          for (Eigen::Index k = 0; k < d; ++k) gj[k] *= an[k];
        }
        const int nu = kPhones + n;
        if (slot_of[nu] < 0) {
          slot_of[nu] = static_cast<int>(unknown_of.size());
          unknown_of.push_back(nu);
          std::fill_n(g.begin() + slot_of[nu] * d, d, 0.0);
        }
        double* gn = &g[static_cast<std::size_t>(slot_of[nu] * d)];
        for (Eigen::Index k = 0; k < d; ++k) gn[k] += 1.0;
        const std::size_t active = unknown_of.size();
        for (std::size_t i = 0; i < active; ++i) {
          const int pi = unknown_of[i];
          const double* gi = &g[i * static_cast<std::size_t>(d)];
          double* bi = &eq.b[static_cast<std::size_t>(pi * d)];
          for (Eigen::Index k = 0; k < d; ++k) {
            weighted[static_cast<std::size_t>(k)] = wn[k] * gi[k];
            bi[k] += weighted[static_cast<std::size_t>(k)] * yt[k];
          }
          for (std::size_t j = i; j < active; ++j) {
            const int pj = unknown_of[j];
            const double* gj = &g[j * static_cast<std::size_t>(d)];
            double* hij = eq.h_at(std::min(pi, pj), std::max(pi, pj));
            for (Eigen::Index k = 0; k < d; ++k) hij[k] += weighted[static_cast<std::size_t>(k)] * gj[k];
          }
        }
      }
    }
  });
  total = NormalEquations(d);
  for (const NormalEquations& part : parts) total.add(part);
}

void DpdsObjective::solve(const NormalEquations& eq, DpdsParameters& parameters) const {
  const Eigen::Index d = dim();
  parameters.mu.setZero(kPhones, d);
  parameters.nu.setZero(kPhones, d);
  Eigen::MatrixXd m(kUnknowns, kUnknowns);
  Eigen::VectorXd rhs(kUnknowns);
  std::vector<int> active;
  for (Eigen::Index k = 0; k < d; ++k) {
    // With R shared the later frames were accumulated with unit weight: scale by 1/R here.
    const double scale = per_phone_output_ ? 1.0 : 1.0 / parameters.output_var(0, k);
    for (int p = 0; p < kUnknowns; ++p) {
      rhs[p] = eq.b[static_cast<std::size_t>(p * d + k)] * scale;
      for (int q = p; q < kUnknowns; ++q) m(p, q) = m(q, p) = eq.h_at(p, q)[k] * scale;
    }
    for (int p = 0; p < kPhones; ++p) {
      if (first_count_[p] == 0.0) continue;
      m(p, p) += first_count_[p] / parameters.first_var(p, k);
      rhs[p] += first_sum_(p, k) / parameters.first_var(p, k);
    }
    // The prior: w (mu - m)^2 and w (nu / (1 - a) - m)^2 add to the diagonal and the right side.
    for (int p = 0; p < kPhones; ++p) {
      const double weight = prior_precision_(p, k), centre = prior_mean_(p, k);
      if (has_mu_prior(p)) {
        m(p, p) += weight;
        rhs[p] += weight * centre;
      }
      if (has_nu_prior(p)) {
        const double gain = 1.0 / (1.0 - parameters.a(p, k));
        m(kPhones + p, kPhones + p) += weight * gain * gain;
        rhs[kPhones + p] += weight * gain * centre;
      }
    }
    // Unknowns that no frame depends on (phones absent, or never starting a track) stay out.
    active.clear();
    double largest = 0.0;
    for (int p = 0; p < kUnknowns; ++p) {
      if (m(p, p) > 0.0) active.push_back(p);
      largest = std::max(largest, m(p, p));
    }
    const auto n = static_cast<Eigen::Index>(active.size());
    Eigen::MatrixXd system(n, n);
    Eigen::VectorXd right(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      right[i] = rhs[active[static_cast<std::size_t>(i)]];
      for (Eigen::Index j = 0; j < n; ++j)
        system(i, j) = m(active[static_cast<std::size_t>(i)], active[static_cast<std::size_t>(j)]);
    }
    // A tiny ridge keeps the system positive definite when a phone's mu and nu are nearly
    // collinear (a close to 1 with few tracks starting on it).
    system.diagonal().array() += 1e-12 * largest;
    const Eigen::VectorXd theta = system.ldlt().solve(right);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int p = active[static_cast<std::size_t>(i)];
      (p < kPhones ? parameters.mu(p, k) : parameters.nu(p - kPhones, k)) = theta[i];
    }
  }
  steady_start(parameters);
}

// A phone that starts no training track starts a generated one at its mean face: the
// distribution of its frames in the contexts it was seen in. Its own steady state
// (I - A)^{-1} nu can lie far outside the faces when A is near I.
void DpdsObjective::steady_start(DpdsParameters& parameters) const {
  for (int p = 0; p < kPhones; ++p) {
    if (first_count_[p] > 0.0 || !is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
    parameters.mu.row(p) = prior_mean_.row(p);
  }
}

Eigen::RowVectorXd DpdsObjective::stationary_mean(const DpdsParameters& parameters, int phone) const {
  if (parameters.a_full.empty()) return parameters.nu.row(phone).array() / (1.0 - parameters.a.row(phone).array());
  const Eigen::MatrixXd gap =
      Eigen::MatrixXd::Identity(dim(), dim()) - parameters.a_full[static_cast<std::size_t>(phone)];
  return gap.partialPivLu().solve(parameters.nu.row(phone).transpose()).transpose();
}

double DpdsObjective::log_prior(const DpdsParameters& parameters) const {
  if (!regularised()) return 0.0;
  double total = 0.0;
  for (int p = 0; p < kPhones; ++p) {
    const auto weight = prior_precision_.row(p).array();
    if (has_mu_prior(p)) total += ((parameters.mu.row(p) - prior_mean_.row(p)).array().square() * weight).sum();
    if (has_nu_prior(p))
      total += ((stationary_mean(parameters, p) - prior_mean_.row(p)).array().square() * weight).sum();
  }
  return -0.5 * total;
}

DpdsObjective::Residuals DpdsObjective::residuals(const DpdsParameters& parameters) const {
  const Eigen::Index d = dim();
  std::vector<Residuals> parts(chunks_.count(), Residuals(d));
  chunks_.run(threads_, [&](std::size_t c, std::size_t begin, std::size_t end) {
    Residuals& r = parts[c];
    const bool full = !parameters.a_full.empty();
    Eigen::VectorXd x(d), next(d);
    for (std::size_t s = begin; s < end; ++s) {
      const std::size_t t0 = starts_[s];
      const phonetics::PhoneId first = phones_[t0];
      x = parameters.mu.row(first).transpose();
      r.first_sq.row(first).array() +=
          (y_.row(static_cast<Eigen::Index>(t0)).transpose() - x).array().square().transpose();
      for (std::size_t t = t0 + 1; t < starts_[s + 1]; ++t) {
        const phonetics::PhoneId n = phones_[t];
        const double* an = parameters.a.row(n).data();
        const double* nun = parameters.nu.row(n).data();
        const double* yt = y_.row(static_cast<Eigen::Index>(t)).data();
        double* sq = r.rest_sq.row(n).data();
        if (full) {
          next.noalias() = parameters.a_full[n] * x;
          x = next + parameters.nu.row(n).transpose();
        }
        for (Eigen::Index k = 0; k < d; ++k) {
          if (!full) x[k] = an[k] * x[k] + nun[k];
          const double e = yt[k] - x[k];
          sq[k] += e * e;
        }
      }
    }
  });
  Residuals total(d);
  for (const Residuals& part : parts) total.add(part);
  return total;
}

double DpdsObjective::evaluate(const Residuals& r, const DpdsParameters& parameters) const {
  double total = 0.0;
  for (int p = 0; p < kPhones; ++p) {
    if (first_count_[p] > 0.0)
      total += (r.first_sq.row(p).array() / parameters.first_var.row(p).array()).sum() +
               first_count_[p] * sum_of_logs(parameters.first_var.row(p));
    if (rest_count_[p] > 0.0)
      total += (r.rest_sq.row(p).array() / parameters.output_var.row(p).array()).sum() +
               rest_count_[p] * sum_of_logs(parameters.output_var.row(p));
  }
  return -0.5 * (total + static_cast<double>(frames()) * static_cast<double>(dim()) * kLog2Pi);
}

double DpdsObjective::update_variances(const Residuals& r, DpdsParameters& parameters) const {
  double tracks = 0.0, later = 0.0;
  for (int p = 0; p < kPhones; ++p) {
    tracks += first_count_[p];
    later += rest_count_[p];
  }
  const Eigen::RowVectorXd pooled_first = (r.first_sq.colwise().sum() / tracks).cwiseMax(floor_.transpose());
  const Eigen::RowVectorXd pooled_rest = (r.rest_sq.colwise().sum() / later).cwiseMax(floor_.transpose());
  for (int p = 0; p < kPhones; ++p) {
    parameters.first_var.row(p) = first_count_[p] >= static_cast<double>(min_first_frames_)
                                      ? (r.first_sq.row(p) / first_count_[p]).cwiseMax(floor_.transpose())
                                      : pooled_first;
    parameters.output_var.row(p) = per_phone_output_ && rest_count_[p] > 0.0
                                       ? (r.rest_sq.row(p) / rest_count_[p]).cwiseMax(floor_.transpose())
                                       : pooled_rest;
  }
  return evaluate(r, parameters);
}

double DpdsObjective::log_likelihood(const DpdsParameters& parameters) const {
  return evaluate(residuals(parameters), parameters);
}

PhoneMatrix DpdsObjective::gradient_a(const DpdsParameters& parameters) const {
  const Eigen::Index d = dim();
  const PhoneMatrix precision = parameters.output_var.cwiseInverse();
  std::vector<PhoneMatrix> parts(chunks_.count(), PhoneMatrix::Zero(kPhones, d));
  chunks_.run(threads_, [&](std::size_t c, std::size_t begin, std::size_t end) {
    PhoneMatrix& gradient = parts[c];
    // sensitivity[j] = dx_t/da_(phone_of[j]) for the phones met so far in the track (eq. 2:
    // dx_t/da_n = delta(n, p_t) x_{t-1} + a_pt dx_{t-1}/da_n; the paper prints x_t for x_{t-1}).
    std::array<int, phonetics::kPhoneCount> slot_of;
    std::vector<phonetics::PhoneId> phone_of;
    phone_of.reserve(phonetics::kPhoneCount);
    std::vector<double> sensitivity(phonetics::kPhoneCount * static_cast<std::size_t>(d));
    Eigen::VectorXd x(d), residual(d);
    for (std::size_t s = begin; s < end; ++s) {
      slot_of.fill(-1);
      phone_of.clear();
      const std::size_t t0 = starts_[s];
      x = parameters.mu.row(phones_[t0]).transpose();
      for (std::size_t t = t0 + 1; t < starts_[s + 1]; ++t) {
        const phonetics::PhoneId n = phones_[t];
        const double* an = parameters.a.row(n).data();
        for (std::size_t j = 0; j < phone_of.size(); ++j) {
          double* dj = &sensitivity[j * static_cast<std::size_t>(d)];
          for (Eigen::Index k = 0; k < d; ++k) dj[k] *= an[k];
        }
        if (slot_of[n] < 0) {
          slot_of[n] = static_cast<int>(phone_of.size());
          phone_of.push_back(n);
          std::fill_n(sensitivity.begin() + slot_of[n] * d, d, 0.0);
        }
        double* dn = &sensitivity[static_cast<std::size_t>(slot_of[n] * d)];
        const double* nun = parameters.nu.row(n).data();
        const double* yt = y_.row(static_cast<Eigen::Index>(t)).data();
        const double* wn = precision.row(n).data();
        for (Eigen::Index k = 0; k < d; ++k) {
          dn[k] += x[k];
          x[k] = an[k] * x[k] + nun[k];
          residual[k] = wn[k] * (yt[k] - x[k]);
        }
        for (std::size_t j = 0; j < phone_of.size(); ++j) {
          const double* dj = &sensitivity[j * static_cast<std::size_t>(d)];
          double* gj = gradient.row(phone_of[j]).data();
          for (Eigen::Index k = 0; k < d; ++k) gj[k] += residual[k] * dj[k];
        }
      }
    }
  });
  PhoneMatrix total = PhoneMatrix::Zero(kPhones, d);
  for (const PhoneMatrix& part : parts) total += part;
  // The prior's -w (s - m) ds/da with s = nu / (1 - a), ds/da = nu / (1 - a)^2.
  for (int p = 0; p < kPhones; ++p) {
    if (!has_nu_prior(p)) continue;
    for (Eigen::Index k = 0; k < d; ++k) {
      const double gap = 1.0 - parameters.a(p, k), nu = parameters.nu(p, k);
      total(p, k) -= prior_precision_(p, k) * (nu / gap - prior_mean_(p, k)) * nu / (gap * gap);
    }
  }
  return total;
}

double DpdsObjective::profile(const PhoneMatrix& a, DpdsParameters& parameters) const {
  const Eigen::Index d = dim();
  parameters.a = a;
  NormalEquations equations(d);
  const PhoneMatrix unit = PhoneMatrix::Ones(kPhones, d);
  if (!per_phone_output_) accumulate(a, unit, equations);
  double previous = -std::numeric_limits<double>::infinity();
  double value = previous;
  // Each round maximises over (mu, nu) given the variances, then over the variances given
  // (mu, nu): the likelihood rises monotonically to the joint maximum.
  for (int round = 0; round < 200; ++round) {
    if (per_phone_output_) accumulate(a, parameters.output_var.cwiseInverse(), equations);
    solve(equations, parameters);
    value = update_variances(residuals(parameters), parameters) + log_prior(parameters);
    if (value - previous <= 1e-13 * std::abs(value)) break;
    previous = value;
  }
  return value;
}

double DpdsObjective::profile_variances(DpdsParameters& parameters) const {
  return update_variances(residuals(parameters), parameters) + log_prior(parameters);
}

void DpdsObjective::full_gradient(const DpdsParameters& parameters, std::vector<Eigen::MatrixXd>& d_a,
                                  PhoneMatrix& d_mu, PhoneMatrix& d_nu) const {
  const Eigen::Index d = dim();
  struct Part {
    std::vector<Eigen::MatrixXd> a;
    PhoneMatrix mu, nu;
  };
  std::vector<Part> parts(chunks_.count(),
                          Part{std::vector<Eigen::MatrixXd>(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d, d)),
                               PhoneMatrix::Zero(kPhones, d), PhoneMatrix::Zero(kPhones, d)});
  chunks_.run(threads_, [&](std::size_t c, std::size_t begin, std::size_t end) {
    Part& part = parts[c];
    FeatureMatrix x;
    Eigen::VectorXd g(d), next(d);
    for (std::size_t s = begin; s < end; ++s) {
      const auto t0 = static_cast<Eigen::Index>(starts_[s]);
      const auto frames = static_cast<Eigen::Index>(starts_[s + 1] - starts_[s]);
      x.resize(frames, d);
      x.row(0) = parameters.mu.row(phones_[starts_[s]]);
      for (Eigen::Index t = 1; t < frames; ++t) {
        const phonetics::PhoneId n = phones_[static_cast<std::size_t>(t0 + t)];
        x.row(t) = (parameters.a_full[n] * x.row(t - 1).transpose()).transpose() + parameters.nu.row(n);
      }
      for (Eigen::Index t = frames - 1; t >= 0; --t) {
        const phonetics::PhoneId n = phones_[static_cast<std::size_t>(t0 + t)];
        const auto& variance = t == 0 ? parameters.first_var : parameters.output_var;
        const Eigen::VectorXd local = ((y_.row(t0 + t) - x.row(t)).cwiseQuotient(variance.row(n))).transpose();
        if (t + 1 < frames) {
          const phonetics::PhoneId later = phones_[static_cast<std::size_t>(t0 + t + 1)];
          next.noalias() = parameters.a_full[later].transpose() * g;
          g = local + next;
        } else {
          g = local;
        }
        if (t > 0) {
          part.a[n].noalias() += g * x.row(t - 1);
          part.nu.row(n) += g.transpose();
        } else {
          part.mu.row(n) += g.transpose();
        }
      }
    }
  });
  d_a.assign(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d, d));
  d_mu = PhoneMatrix::Zero(kPhones, d);
  d_nu = PhoneMatrix::Zero(kPhones, d);
  for (const Part& part : parts) {
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) d_a[p] += part.a[p];
    d_mu += part.mu;
    d_nu += part.nu;
  }
  for (int p = 0; p < kPhones; ++p) {
    const auto weight = prior_precision_.row(p).array();
    if (has_mu_prior(p)) d_mu.row(p) -= ((parameters.mu.row(p) - prior_mean_.row(p)).array() * weight).matrix();
    if (!has_nu_prior(p)) continue;
    const Eigen::MatrixXd& a = parameters.a_full[static_cast<std::size_t>(p)];
    const Eigen::RowVectorXd s = stationary_mean(parameters, p);
    const Eigen::VectorXd r = ((s - prior_mean_.row(p)).array() * weight).matrix().transpose();
    const Eigen::VectorXd z = (Eigen::MatrixXd::Identity(d, d) - a).transpose().partialPivLu().solve(r);
    d_nu.row(p) -= z.transpose();
    d_a[static_cast<std::size_t>(p)].noalias() -= z * s;
  }
}

namespace {

// Runs L-BFGS (minimising) from x; a problem remembers its best evaluation, since a line search
// that fails near the optimum (rounding) leaves x at its last trial.
template <typename Problem>
void minimise(Problem& problem, Eigen::VectorXd& x, const FitOptions& options, const char* what) {
  LBFGSpp::LBFGSParam<double> param;
  param.m = 10;
  param.epsilon = 1e-10;
  param.epsilon_rel = 1e-10;
  param.past = 1;
  param.delta = options.tolerance;
  param.max_iterations = options.max_iterations;
  LBFGSpp::LBFGSSolver<double> solver(param);
  double value = 0.0;
  int iterations = 0;
  try {
    iterations = solver.minimize(problem, x, value);
  } catch (const std::exception& e) {
    info("{}: L-BFGS stopped ({})", what, e.what());
  }
  info("{}: {} iterations, {} evaluations, log-likelihood + log-prior per frame {:.6f}", what, iterations,
       problem.evaluations(), problem.best_objective_per_frame());
}

// What both L-BFGS problems share: the objective, the scale (per frame and dimension, for
// conditioning), and the best evaluation so far, since a line search that fails near the
// optimum (rounding) leaves x at its last trial.
class TrackedProblem {
 public:
  TrackedProblem(const DpdsObjective& objective, const DpdsParameters& start)
      : objective_(objective),
        scale_(1.0 / (static_cast<double>(objective.frames()) * static_cast<double>(objective.dim()))),
        current_(start),
        best_(start) {}
  const DpdsParameters& best() const { return best_; }
  double best_objective_per_frame() const { return -best_value_ / scale_ / static_cast<double>(objective_.frames()); }
  int evaluations() const { return evaluations_; }

 protected:
  // Records the evaluation of current_ with value `value`; returns what L-BFGS should see.
  double record(double value) {
    ++evaluations_;
    if (!std::isfinite(value)) return std::numeric_limits<double>::max();
    if (value < best_value_) {
      best_value_ = value;
      best_ = current_;
    }
    return value;
  }
  const DpdsObjective& objective_;
  double scale_;
  DpdsParameters current_;

 private:
  DpdsParameters best_;
  double best_value_ = std::numeric_limits<double>::infinity();
  int evaluations_ = 0;
};

// Diagonal transitions: the negative profile objective over theta, a = kMaxTransition tanh(theta).
class ProfileProblem : public TrackedProblem {
 public:
  using TrackedProblem::TrackedProblem;
  double operator()(const Eigen::VectorXd& theta, Eigen::VectorXd& gradient) {
    const Eigen::Index d = objective_.dim();
    const Eigen::Map<const PhoneMatrix> t(theta.data(), kPhones, d);
    const PhoneMatrix tanh_t = t.array().tanh().matrix();
    const PhoneMatrix a = kMaxTransition * tanh_t;
    const double value = -objective_.profile(a, current_) * scale_;
    const PhoneMatrix da = objective_.gradient_a(current_);
    Eigen::Map<PhoneMatrix> g(gradient.data(), kPhones, d);
    g = (-scale_ * kMaxTransition) * da.cwiseProduct((1.0 - tanh_t.array().square()).matrix());
    return record(value);
  }
};

// Full transitions: x = [vec(A_p) for every phone, mu (row-major), nu (row-major)]; the
// variances are profiled out, so the gradient is the partial one (envelope theorem).
class FullProblem : public TrackedProblem {
 public:
  using TrackedProblem::TrackedProblem;

  static Eigen::VectorXd pack(const DpdsParameters& p) {
    const Eigen::Index d = p.mu.cols(), block = d * d, table = p.mu.size();
    Eigen::VectorXd x(static_cast<Eigen::Index>(phonetics::kPhoneCount) * block + 2 * table);
    for (std::size_t n = 0; n < phonetics::kPhoneCount; ++n)
      x.segment(static_cast<Eigen::Index>(n) * block, block) =
          Eigen::Map<const Eigen::VectorXd>(p.a_full[n].data(), block);
    x.segment(static_cast<Eigen::Index>(phonetics::kPhoneCount) * block, table) =
        Eigen::Map<const Eigen::VectorXd>(p.mu.data(), table);
    x.tail(table) = Eigen::Map<const Eigen::VectorXd>(p.nu.data(), table);
    return x;
  }

  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) {
    const Eigen::Index d = objective_.dim(), block = d * d, table = current_.mu.size();
    for (std::size_t n = 0; n < phonetics::kPhoneCount; ++n)
      current_.a_full[n] = Eigen::Map<const Eigen::MatrixXd>(x.data() + static_cast<Eigen::Index>(n) * block, d, d);
    current_.mu =
        Eigen::Map<const PhoneMatrix>(x.data() + static_cast<Eigen::Index>(phonetics::kPhoneCount) * block, kPhones, d);
    current_.nu = Eigen::Map<const PhoneMatrix>(
        x.data() + static_cast<Eigen::Index>(phonetics::kPhoneCount) * block + table, kPhones, d);
    const double value = -objective_.profile_variances(current_) * scale_;
    DpdsParameters g;
    objective_.full_gradient(current_, g.a_full, g.mu, g.nu);
    gradient = -scale_ * pack(g);
    return record(value);
  }
};

}  // namespace

void DpdsModel::fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) {
  per_phone_output_ = options.per_phone_output_noise.value_or(false);
  const DpdsObjective objective(tracks, parents_, options);
  DpdsParameters start;
  objective.initial_variances(start);
  // Start from each phone's regression of y_t on y_{t-1}, kept well inside the stable region.
  PhoneMatrix a, nu, residual_var;
  TransitionMoments(tracks, dim_).regress(0.9, variance_floor(tracks, options.variance_floor), a, nu, residual_var);
  const PhoneMatrix theta0 = (a / kMaxTransition).array().atanh().matrix();

  ProfileProblem problem(objective, start);
  Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(theta0.data(), theta0.size());
  minimise(problem, theta, options, "dpds");
  if (problem.best().mu.size() == 0)
    throw Error("dpds: no parameters give the training tracks a finite likelihood (are their features degenerate?)");
  DpdsParameters best = problem.best();
  if (options.full_transition) fit_full_transitions(objective, best, options);

  chain_.reset(dim_);
  chain_.a = best.a;
  chain_.a_full = best.a_full;
  chain_.mu = best.mu;
  chain_.nu = best.nu;
  chain_.first_output_var = best.first_var;
  chain_.output_var = best.output_var;
  for (PhoneMatrix* table : {&chain_.a, &chain_.mu, &chain_.nu, &chain_.first_output_var, &chain_.output_var})
    fill_backed_off_rows(*table, parents_);
  if (chain_.full())
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) chain_.a_full[p] = chain_.a_full[parents_[p]];
}

// From the diagonal optimum, (A, mu, nu) together by L-BFGS. Nothing bounds a full A's spectral
// radius: the data do (an unstable A explains bounded tracks badly); a warning says if it fails.
void DpdsModel::fit_full_transitions(const DpdsObjective& objective, DpdsParameters& parameters,
                                     const FitOptions& options) {
  parameters.a_full.clear();
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    parameters.a_full.push_back(parameters.a.row(static_cast<Eigen::Index>(p)).transpose().asDiagonal());
  FullProblem problem(objective, parameters);
  Eigen::VectorXd x = FullProblem::pack(parameters);
  minimise(problem, x, options, "dpds (full transitions)");
  parameters = problem.best();
  objective.steady_start(parameters);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
    const double radius = parameters.a_full[p].eigenvalues().cwiseAbs().maxCoeff();
    if (radius >= 1.0)
      warn("dpds: the full transition of phone {} is unstable (spectral radius {:.3f})",
           phonetics::phone_name(static_cast<phonetics::PhoneId>(p)), radius);
  }
}

double DpdsModel::log_likelihood(const track::Track& track) const {
  check_track(track);
  const std::vector<phonetics::PhoneId> phones = resolve(track.phones);
  const FeatureMatrix mean = chain_.mean_trajectory(phones);
  double total = log_normal_diagonal(track.features.row(0), mean.row(0), chain_.first_output_var.row(phones[0]));
  for (std::size_t t = 1; t < phones.size(); ++t) {
    const auto row = static_cast<Eigen::Index>(t);
    total += log_normal_diagonal(track.features.row(row), mean.row(row), chain_.output_var.row(phones[t]));
  }
  return total / static_cast<double>(phones.size());
}

void DpdsModel::write_parameters(nlohmann::json& json) const {
  json["output_noise"] = per_phone_output_ ? "per_phone" : "shared";
  nlohmann::json phones = nlohmann::json::object();
  write_transitions(json, phones);
  write_tables(phones, {{"mu", &chain_.mu}, {"nu", &chain_.nu}, {"first_variance", &chain_.first_output_var}},
               parents_);
  if (per_phone_output_)
    write_rows(phones, "output_variance", chain_.output_var, parents_);
  else
    json["output_variance"] = vector_to_json(chain_.output_var.row(0).transpose());
  json["phones"] = phones;
}

void DpdsModel::read_parameters(const nlohmann::json& json, const std::filesystem::path& source) {
  per_phone_output_ = read_choice(json, "output_noise", {"shared", "per_phone"}, source) == "per_phone";
  const nlohmann::json& phones = require_object(json, "phones", source);
  read_transitions(json, phones, source);
  read_tables(phones, {{"mu", &chain_.mu}, {"nu", &chain_.nu}, {"first_variance", &chain_.first_output_var, true}},
              dim_, parents_, source);
  if ((chain_.a.array().abs() >= 1.0).any()) throw Error("a transition coefficient has |a| >= 1 (unstable)", source);
  if (per_phone_output_) {
    chain_.output_var = read_rows(phones, "output_variance", dim_, parents_, source, true);
  } else {
    const auto it = json.find("output_variance");
    if (it == json.end()) throw Error("missing \"output_variance\"", source);
    chain_.output_var =
        vector_from_json(*it, dim_, "\"output_variance\"", source, true).transpose().replicate(kPhones, 1);
  }
}

}  // namespace lipmotion::dynamics
