// Tracks drawn from known models, written out here independently of the library's generators
// so that a wrong formula in the library cannot cancel itself out.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "dynamics/model.hpp"
#include "phonetics/phone_set.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics::testing {

// Every frame `stream` gives for `phones` pushed one by one and then finished, at most `rows`;
// `popped` is how many it gave.
inline FeatureMatrix stream_whole(FrameStream& stream, const std::vector<phonetics::PhoneId>& phones, Eigen::Index rows,
                                  Eigen::Index dim, Eigen::Index& popped) {
  FeatureMatrix streamed(rows, dim);
  popped = 0;
  for (const phonetics::PhoneId phone : phones) {
    stream.push(phone);
    while (popped < rows && stream.pop(streamed.row(popped).data())) ++popped;
  }
  stream.finish();
  while (popped < rows && stream.pop(streamed.row(popped).data())) ++popped;
  return streamed;
}

using Table = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Phone sequences with realistic durations at 25 fps: silence (3-10 frames), then phones of
// 2-8 frames each drawn from the 39 speech phones (and now and then a breath), then silence.
inline std::vector<phonetics::PhoneId> random_phones(std::mt19937_64& rng, std::size_t frames) {
  std::uniform_int_distribution<int> speech(0, 38), duration(2, 8), pause(3, 10);
  std::bernoulli_distribution breath(0.02);
  std::vector<phonetics::PhoneId> phones(static_cast<std::size_t>(pause(rng)), phonetics::kSilence);
  while (phones.size() + 10 < frames) {
    const phonetics::PhoneId p = breath(rng) ? phonetics::kBreath : static_cast<phonetics::PhoneId>(speech(rng));
    phones.insert(phones.end(), static_cast<std::size_t>(duration(rng)), p);
  }
  phones.resize(frames, phonetics::kSilence);
  return phones;
}

// A DPDS (or, with process noise, an SLDS; without output noise, an AR-HMM), diagonal.
struct TrueLinearModel {
  Table a, mu, nu, first_var, process_var, output_var;

  static TrueLinearModel random(std::mt19937_64& rng, Eigen::Index d, double output_sd, double process_sd) {
    std::uniform_real_distribution<double> transition(-0.95, 0.95), scale(0.5, 1.5);
    std::normal_distribution<double> normal(0.0, 1.0);
    TrueLinearModel m;
    const Eigen::Index n = static_cast<Eigen::Index>(phonetics::kPhoneCount);
    m.a = Table::NullaryExpr(n, d, [&] { return transition(rng); });
    m.mu = Table::NullaryExpr(n, d, [&] { return normal(rng); });
    m.nu = Table::NullaryExpr(n, d, [&] { return normal(rng); });
    m.first_var = Table::NullaryExpr(n, d, [&] { return std::pow(output_sd * scale(rng), 2); });
    m.output_var = Table::NullaryExpr(1, d, [&] { return std::pow(output_sd * scale(rng), 2); }).replicate(n, 1);
    m.process_var = Table::NullaryExpr(n, d, [&] { return std::pow(process_sd * scale(rng), 2); });
    return m;
  }

  // The noiseless path x_1 = mu, x_t = a x_{t-1} + nu.
  FeatureMatrix mean(const std::vector<phonetics::PhoneId>& phones) const {
    FeatureMatrix x(static_cast<Eigen::Index>(phones.size()), a.cols());
    for (std::size_t t = 0; t < phones.size(); ++t) {
      const auto row = static_cast<Eigen::Index>(t);
      const phonetics::PhoneId p = phones[t];
      x.row(row) = t == 0 ? Eigen::RowVectorXd(mu.row(p))
                          : Eigen::RowVectorXd(a.row(p).cwiseProduct(x.row(row - 1)) + nu.row(p));
    }
    return x;
  }

  // x_1 ~ N(mu, first_var) when the process is noisy (else x_1 = mu and y_1 has first_var),
  // x_t = a x_{t-1} + nu + N(0, process_var), y_t = x_t + N(0, output_var).
  track::Track draw(const std::vector<phonetics::PhoneId>& phones, std::mt19937_64& rng, bool process_noise,
                    bool output_noise) const {
    std::normal_distribution<double> normal(0.0, 1.0);
    const Eigen::Index d = a.cols();
    track::Track track;
    track.fps = FrameRate{25, 1};
    track.phones = phones;
    track.features.resize(static_cast<Eigen::Index>(phones.size()), d);
    Eigen::RowVectorXd x(d);
    for (std::size_t t = 0; t < phones.size(); ++t) {
      const phonetics::PhoneId p = phones[t];
      for (Eigen::Index k = 0; k < d; ++k) {
        if (t == 0)
          x[k] = mu(p, k) + (process_noise ? std::sqrt(first_var(p, k)) * normal(rng) : 0.0);
        else
          x[k] = a(p, k) * x[k] + nu(p, k) + (process_noise ? std::sqrt(process_var(p, k)) * normal(rng) : 0.0);
        const double noise_var = t == 0 && !process_noise ? first_var(p, k) : output_var(p, k);
        track.features(static_cast<Eigen::Index>(t), k) =
            x[k] + (output_noise ? std::sqrt(noise_var) * normal(rng) : 0.0);
      }
    }
    return track;
  }
};

inline std::vector<track::Track> draw_tracks(const TrueLinearModel& model, std::mt19937_64& rng, std::size_t count,
                                             std::size_t frames, bool process_noise, bool output_noise) {
  std::vector<track::Track> tracks;
  for (std::size_t i = 0; i < count; ++i)
    tracks.push_back(model.draw(random_phones(rng, frames), rng, process_noise, output_noise));
  return tracks;
}

// 60 tracks of 60 to 79 frames from a random two-feature linear model (process noise off,
// output noise on): training data for what every model learns after its fit.
inline std::vector<track::Track> two_feature_tracks(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto truth = TrueLinearModel::random(rng, 2, 0.3, 0.0);
  std::vector<track::Track> tracks;
  for (int i = 0; i < 60; ++i) tracks.push_back(truth.draw(random_phones(rng, 60 + i % 20), rng, false, true));
  return tracks;
}

// RMS of (generated - truth) relative to the spread (standard deviation) of the truth.
inline double relative_rms(const FeatureMatrix& generated, const FeatureMatrix& truth) {
  const double rms = std::sqrt((generated - truth).array().square().mean());
  const double spread = std::sqrt((truth.rowwise() - truth.colwise().mean()).array().square().mean());
  return rms / spread;
}

// The worst relative RMS error of the model's most likely trajectory against the true mean,
// over `count` unseen phone sequences of 120 frames.
template <typename Model>
double worst_generation_error(const Model& model, const TrueLinearModel& truth, std::mt19937_64& rng, int count) {
  double worst = 0.0;
  for (int i = 0; i < count; ++i) {
    const std::vector<phonetics::PhoneId> phones = random_phones(rng, 120);
    worst = std::max(worst, relative_rms(model.most_likely(phones, Generation::plain), truth.mean(phones)));
  }
  return worst;
}

}  // namespace lipmotion::dynamics::testing
