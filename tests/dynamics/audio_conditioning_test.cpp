// The audio conditioning against its definition (dynamics/audio_conditioning.hpp): its weights
// are the ridge solution of the sparse per-class design written out here; given residuals that are
// a per-class linear function of the stacked audio it recovers that function; given audio that
// says nothing it shrinks to nearly nothing; its smoothing is the kernel's; and it goes through the
// model file (version 4 only when the model has one), with malformed entries refused.
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "dynamics/audio_conditioning.hpp"
#include "dynamics/model.hpp"
#include "phonetics/phone_set.hpp"
#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

using ::testing::HasSubstr;
using phonetics::PhoneId;

PhoneId phone(const char* name) { return *phonetics::find_phone(name); }

// Audio features: smooth random processes (an AR(1) per column), as MFCCs are at the video rate.
FeatureMatrix random_audio(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index q) {
  std::normal_distribution<double> normal(0.0, 1.0);
  FeatureMatrix a(frames, q);
  for (Eigen::Index k = 0; k < q; ++k) {
    double x = normal(rng);
    for (Eigen::Index t = 0; t < frames; ++t) {
      x = 0.7 * x + normal(rng);
      a(t, k) = x;
    }
  }
  return a;
}

// The stacked features of frame t, edge frames replicated: written out independently.
Eigen::RowVectorXd stacked(const FeatureMatrix& audio, Eigen::Index t, int context) {
  Eigen::RowVectorXd z((2 * context + 1) * audio.cols());
  for (int k = -context; k <= context; ++k) {
    const Eigen::Index s = std::min<Eigen::Index>(std::max<Eigen::Index>(t + k, 0), audio.rows() - 1);
    z.segment((k + context) * audio.cols(), audio.cols()) = audio.row(s);
  }
  return z;
}

struct Data {
  std::vector<FeatureMatrix> real, paths, audio;
  std::vector<std::vector<PhoneId>> phones;
  std::vector<AudioConditioningSample> samples() const {
    std::vector<AudioConditioningSample> out;
    for (std::size_t i = 0; i < real.size(); ++i) out.push_back({&real[i], &paths[i], phones[i], &audio[i]});
    return out;
  }
};

// Sequences whose residual (real − path) is a per-class linear function of the audio around each
// frame, through `truth` (per class, the stacked features' weights), plus `noise`.
Data make_data(std::mt19937_64& rng, int sequences, Eigen::Index frames, Eigen::Index q, int context,
               const std::vector<Eigen::MatrixXd>& truth, double noise) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Data d;
  const Eigen::Index dim = truth.front().cols();
  for (int s = 0; s < sequences; ++s) {
    d.audio.push_back(random_audio(rng, frames, q));
    d.phones.push_back(testing::random_phones(rng, static_cast<std::size_t>(frames)));
    FeatureMatrix path(frames, dim), real(frames, dim);
    for (Eigen::Index t = 0; t < frames; ++t) {
      const int c = audio_phone_class(d.phones.back()[static_cast<std::size_t>(t)]);
      for (Eigen::Index k = 0; k < dim; ++k) path(t, k) = 5.0 * std::sin(0.1 * static_cast<double>(t + 7 * s + k));
      real.row(t) = path.row(t) + stacked(d.audio.back(), t, context) * truth[static_cast<std::size_t>(c)];
      for (Eigen::Index k = 0; k < dim; ++k) real(t, k) += noise * normal(rng);
    }
    d.paths.push_back(path);
    d.real.push_back(real);
  }
  return d;
}

std::vector<Eigen::MatrixXd> random_truth(std::mt19937_64& rng, Eigen::Index rows, Eigen::Index dim) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Eigen::MatrixXd> truth;
  for (int c = 0; c < kAudioPhoneClasses; ++c) {
    Eigen::MatrixXd w(rows, dim);
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = normal(rng);
    truth.push_back(w);
  }
  return truth;
}

AudioConditioningOptions options(int context, int smoothing, bool per_class = true) {
  AudioConditioningOptions o;
  o.context = context;
  o.smoothing = smoothing;
  o.per_class = per_class;
  return o;
}

double rms(const FeatureMatrix& x) { return std::sqrt(x.squaredNorm() / static_cast<double>(x.size())); }

TEST(AudioConditioning, PhoneClassesAreTheVisemicGroups) {
  EXPECT_EQ(audio_phone_class(phone("SIL")), 0);
  EXPECT_EQ(audio_phone_class(phone("BR")), 0);
  for (const char* p : {"P", "B", "M"}) EXPECT_EQ(audio_phone_class(phone(p)), 1) << p;
  for (const char* p : {"F", "V"}) EXPECT_EQ(audio_phone_class(phone(p)), 2) << p;
  for (const char* p : {"AA", "AE", "AH", "AO", "AW", "AY"}) EXPECT_EQ(audio_phone_class(phone(p)), 3) << p;
  for (const char* p : {"EH", "ER", "EY", "IH", "IY", "OW", "OY", "UH", "UW"}) EXPECT_EQ(audio_phone_class(phone(p)), 4) << p;
  for (const char* p : {"S", "T", "HH", "W", "CH", "NG"}) EXPECT_EQ(audio_phone_class(phone(p)), 5) << p;
}

// One sequence is not cross-validated (λ = 1000): the weights must then be exactly the ridge
// solution of the explicit design [z, one-hot(class) ⊗ z, one-hot(class), 1] with the penalty
// λ Σ_j s_j² w_j² (s_j² the design column's variance), the last column free.
TEST(AudioConditioning, WeightsAreTheRidgeSolutionOfTheExplicitDesign) {
  std::mt19937_64 rng(11);
  const int context = 1;
  const Eigen::Index q = 3, dim = 2, block = (2 * context + 1) * q;
  const Data d = make_data(rng, 1, 400, q, context, random_truth(rng, block, dim), 0.5);
  const auto samples = d.samples();
  const AudioConditioning fitted = AudioConditioning::fit(samples, options(context, 0), "test features", 1);
  ASSERT_EQ(fitted.lambdas().size(), dim);
  EXPECT_DOUBLE_EQ(fitted.lambdas()[0], 1000.0);

  const Eigen::Index frames = d.real[0].rows();
  const Eigen::Index width = block * (1 + kAudioPhoneClasses) + kAudioPhoneClasses + 1;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(frames, width);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const int c = audio_phone_class(d.phones[0][static_cast<std::size_t>(t)]);
    const Eigen::RowVectorXd z = stacked(d.audio[0], t, context);
    x.block(t, 0, 1, block) = z;
    x.block(t, block * (1 + c), 1, block) = z;
    x(t, block * (1 + kAudioPhoneClasses) + c) = 1.0;
    x(t, width - 1) = 1.0;
  }
  const Eigen::MatrixXd r = d.real[0] - d.paths[0];
  Eigen::VectorXd penalty(width);
  for (Eigen::Index j = 0; j < width; ++j) {
    const double mean = x.col(j).mean();
    penalty[j] = j + 1 == width ? 0.0 : std::max(x.col(j).squaredNorm() / static_cast<double>(frames) - mean * mean, 1e-12);
  }
  Eigen::MatrixXd a = x.transpose() * x;
  a.diagonal() += 1000.0 * penalty;
  const Eigen::MatrixXd w = a.ldlt().solve(x.transpose() * r);
  // The correction of the explicit weights on the same sequence.
  const FeatureMatrix expected = x * w;
  const FeatureMatrix got = fitted.correction(d.audio[0], d.phones[0]);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, expected.cwiseAbs().maxCoeff()));
}

TEST(AudioConditioning, RecoversAPerClassLinearMapOfTheAudio) {
  std::mt19937_64 rng(3);
  const int context = 2;
  const Eigen::Index q = 4, dim = 3;
  const auto truth = random_truth(rng, (2 * context + 1) * q, dim);
  const Data train = make_data(rng, 40, 150, q, context, truth, 0.1);
  const auto samples = train.samples();
  const AudioConditioning fitted = AudioConditioning::fit(samples, options(context, 0), "test features", 2);
  EXPECT_EQ(fitted.audio_features(), q);
  EXPECT_EQ(fitted.dim(), dim);
  EXPECT_EQ(fitted.feature_recipe(), "test features");
  // On new sequences, the correction is the true residual up to the noise and a little shrinkage.
  const Data test = make_data(rng, 5, 150, q, context, truth, 0.0);
  for (std::size_t i = 0; i < test.real.size(); ++i) {
    const FeatureMatrix residual = test.real[i] - test.paths[i];
    const FeatureMatrix error = fitted.correction(test.audio[i], test.phones[i]) - residual;
    EXPECT_LT(rms(error), 0.05 * rms(residual)) << "sequence " << i;
  }
  // Without the per-class part the same data cannot be explained.
  const AudioConditioning common = AudioConditioning::fit(samples, options(context, 0, false), "test features", 2);
  const FeatureMatrix residual = test.real[0] - test.paths[0];
  EXPECT_GT(rms(common.correction(test.audio[0], test.phones[0]) - residual), 0.3 * rms(residual));
}

TEST(AudioConditioning, AudioThatSaysNothingShrinksTheCorrectionToNearlyNothing) {
  std::mt19937_64 rng(5);
  const Eigen::Index q = 4, dim = 2;
  std::vector<Eigen::MatrixXd> zero(kAudioPhoneClasses, Eigen::MatrixXd::Zero(9 * q, dim));
  const Data train = make_data(rng, 30, 120, q, 4, zero, 1.0);
  const auto samples = train.samples();
  const AudioConditioning fitted = AudioConditioning::fit(samples, options(4, 0), "test features", 2);
  EXPECT_GE(fitted.lambdas().minCoeff(), 1e3);
  const Data test = make_data(rng, 3, 120, q, 4, zero, 1.0);
  EXPECT_LT(rms(fitted.correction(test.audio[0], test.phones[0])), 0.2);
}

TEST(AudioConditioning, SmoothingIsTheKernelAppliedToTheCorrection) {
  std::mt19937_64 rng(9);
  const Eigen::Index q = 3, dim = 2;
  const Data d = make_data(rng, 8, 60, q, 1, random_truth(rng, 3 * q, dim), 0.2);
  const auto samples = d.samples();
  const AudioConditioning raw = AudioConditioning::fit(samples, options(1, 0), "f", 1);
  nlohmann::json json = raw.to_json();
  json["smoothing"] = 2;
  const AudioConditioning smoothed = AudioConditioning::from_json(json, dim, "model.json");
  FeatureMatrix expected = raw.correction(d.audio[0], d.phones[0]);
  for (int pass = 0; pass < 2; ++pass) {
    const FeatureMatrix x = expected;
    const Eigen::Index last = x.rows() - 1;
    for (Eigen::Index t = 0; t <= last; ++t)
      expected.row(t) = 0.25 * x.row(std::max<Eigen::Index>(t - 1, 0)) + 0.5 * x.row(t) +
                        0.25 * x.row(std::min<Eigen::Index>(t + 1, last));
  }
  EXPECT_LT((smoothed.correction(d.audio[0], d.phones[0]) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

// Audio far outside what it learnt (another voice, a synthesiser) asks for any correction: the
// corrected path stays within the training range widened by a tenth, and where the path itself is
// beyond it, the path's value is the bound.
TEST(AudioConditioning, TheCorrectedPathStaysWithinTheTrainingRange) {
  std::mt19937_64 rng(12);
  const Eigen::Index q = 3, dim = 2;
  const Data d = make_data(rng, 10, 80, q, 1, random_truth(rng, 3 * q, dim), 0.2);
  const auto samples = d.samples();
  const AudioConditioning fitted = AudioConditioning::fit(samples, options(1, 0), "f", 1);
  Eigen::RowVectorXd low = d.real[0].colwise().minCoeff(), high = d.real[0].colwise().maxCoeff();
  for (const FeatureMatrix& r : d.real) {
    low = low.cwiseMin(r.colwise().minCoeff());
    high = high.cwiseMax(r.colwise().maxCoeff());
  }
  const Eigen::RowVectorXd margin = 0.1 * (high - low);
  EXPECT_LT((fitted.low() - (low - margin)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((fitted.high() - (high + margin)).cwiseAbs().maxCoeff(), 1e-12);
  // In range: exactly path + correction.
  FeatureMatrix path = d.paths[0];
  fitted.correct(path, d.audio[0], d.phones[0]);
  const FeatureMatrix unbounded = d.paths[0] + fitted.correction(d.audio[0], d.phones[0]);
  for (Eigen::Index i = 0; i < path.size(); ++i) {
    if (unbounded.data()[i] > fitted.low()[i % dim] && unbounded.data()[i] < fitted.high()[i % dim]) {
      EXPECT_EQ(path.data()[i], unbounded.data()[i]);
    }
  }
  // Absurd audio: within the bounds everywhere; a path beyond them keeps its own value at most.
  const FeatureMatrix loud = 1000.0 * d.audio[0];
  FeatureMatrix wild = d.paths[0];
  fitted.correct(wild, loud, d.phones[0]);
  for (Eigen::Index t = 0; t < wild.rows(); ++t)
    for (Eigen::Index k = 0; k < dim; ++k) {
      EXPECT_GE(wild(t, k), fitted.low()[k]);
      EXPECT_LE(wild(t, k), fitted.high()[k]);
    }
  FeatureMatrix beyond = FeatureMatrix::Constant(d.paths[0].rows(), dim, 1e6);
  fitted.correct(beyond, loud, d.phones[0]);
  EXPECT_LE(beyond.maxCoeff(), 1e6);
  EXPECT_GE(beyond.minCoeff(), fitted.low().minCoeff());
}

TEST(AudioConditioning, RefusesSequencesThatDoNotFit) {
  std::mt19937_64 rng(1);
  Data d = make_data(rng, 3, 50, 2, 1, random_truth(rng, 6, 2), 0.1);
  d.audio[1] = random_audio(rng, 49, 2);
  const auto samples = d.samples();
  try {
    AudioConditioning::fit(samples, options(1, 0), "f", 1);
    FAIL() << "fitted sequences of different lengths";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("training sequence 2"));
    EXPECT_THAT(e.what(), HasSubstr("49 of audio"));
  }
  EXPECT_THROW(AudioConditioning::fit({}, options(1, 0), "f", 1), Error);
  EXPECT_THROW(options(-1, 0).validate(), UsageError);
  EXPECT_THROW(options(26, 0).validate(), UsageError);
  EXPECT_THROW(options(4, 11).validate(), UsageError);
  const auto all = d.samples();
  const AudioConditioning fitted = AudioConditioning::fit(std::span(all).subspan(0, 1), options(1, 0), "f", 1);
  EXPECT_THROW(fitted.correction(d.audio[0], std::vector<PhoneId>(10, phonetics::kSilence)), Error);
  EXPECT_THROW(fitted.correction(random_audio(rng, 50, 3), d.phones[0]), Error);
}

TEST(AudioConditioning, MalformedEntriesAreRefusedOnLoad) {
  std::mt19937_64 rng(2);
  const Data d = make_data(rng, 2, 40, 2, 1, random_truth(rng, 6, 2), 0.1);
  const auto samples = d.samples();
  const nlohmann::json good = AudioConditioning::fit(samples, options(1, 0), "f", 1).to_json();
  EXPECT_NO_THROW(AudioConditioning::from_json(good, 2, "m.json"));
  const auto refused = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& part) {
    nlohmann::json bad = good;
    edit(bad);
    try {
      AudioConditioning::from_json(bad, 2, "m.json");
      ADD_FAILURE() << "loaded: " << part;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(part));
      EXPECT_THAT(e.what(), HasSubstr("m.json"));
    }
  };
  refused([](nlohmann::json& j) { j["version"] = 3; }, "\"version\"");
  refused([](nlohmann::json& j) { j.erase("features"); }, "\"features\"");
  refused([](nlohmann::json& j) { j["context"] = 2; }, "weights");
  refused([](nlohmann::json& j) { j["context"] = 1000; }, "\"context\"");
  refused([](nlohmann::json& j) { j["audio_features"] = 100000; }, "\"audio_features\"");
  refused([](nlohmann::json& j) { j["weights"][0][0] = "x"; }, "weights");
  refused([](nlohmann::json& j) { j["lambdas"][0] = -1.0; }, "lambdas");
  refused([](nlohmann::json& j) { j.erase("per_class"); }, "per_class");
  refused([](nlohmann::json& j) { j["low"][0] = 1e9; }, "low bound");
  refused([](nlohmann::json& j) { j.erase("high"); }, "high");
  EXPECT_THROW(AudioConditioning::from_json(good, 3, "m.json"), Error);  // another model width
  // Version 1 had no bounds: it loads, unbounded.
  nlohmann::json first = good;
  first["version"] = 1;
  first.erase("low");
  first.erase("high");
  const AudioConditioning unbounded = AudioConditioning::from_json(first, 2, "m.json");
  EXPECT_TRUE(std::isinf(unbounded.low()[0]) && unbounded.low()[0] < 0);
  EXPECT_TRUE(std::isinf(unbounded.high()[1]) && unbounded.high()[1] > 0);
  EXPECT_THROW(AudioConditioning::from_json(nlohmann::json::array(), 2, "m.json"), Error);
}

// A model with the conditioning: its file says version 4 and gives back the same generation; the
// model without one stays at version 3; plain generation ignores the audio.
TEST(AudioConditioning, GoesThroughTheModelFile) {
  std::mt19937_64 rng(4);
  const auto truth = testing::TrueLinearModel::random(rng, 3, 0.3, 0.0);
  std::vector<track::Track> tracks;
  std::vector<FeatureMatrix> audio;
  for (int s = 0; s < 12; ++s) {
    tracks.push_back(truth.draw(testing::random_phones(rng, 100), rng, false, true));
    audio.push_back(random_audio(rng, 100, 4));
    // The face moves with the audio's first column too: something for the conditioning to learn.
    tracks.back().features.col(0) += 2.0 * audio.back().col(0);
  }
  auto model = make_model(ModelKind::dpds);
  FitOptions fit;
  fit.max_iterations = 30;
  model->fit(tracks, fit);
  EXPECT_EQ(model->to_json()["version"], 3);
  model->fit_audio_conditioning(tracks, audio, fit.audio, "test features", 1);
  ASSERT_NE(model->audio_conditioning(), nullptr);
  const nlohmann::json json = model->to_json();
  EXPECT_EQ(json["version"], 4);
  auto loaded = make_model(ModelKind::dpds);
  loaded->from_json(json, "model.json");
  ASSERT_NE(loaded->audio_conditioning(), nullptr);
  const auto& phones = tracks[0].phones;
  const FeatureMatrix with = model->most_likely(phones, Generation::motion_filtered, kDefaultResidualSeed, &audio[0]);
  EXPECT_EQ(with, loaded->most_likely(phones, Generation::motion_filtered, kDefaultResidualSeed, &audio[0]));
  const FeatureMatrix without = model->most_likely(phones);
  EXPECT_GT((with - without).cwiseAbs().maxCoeff(), 0.1);
  // The correction follows the audio: nearer the real track than the path without it.
  EXPECT_LT((with - tracks[0].features).squaredNorm(), (without - tracks[0].features).squaredNorm());
  EXPECT_EQ(model->most_likely(phones, Generation::plain, kDefaultResidualSeed, &audio[0]),
            model->most_likely(phones, Generation::plain));
  // Disabled: none learnt.
  AudioConditioningOptions off = fit.audio;
  off.enabled = false;
  model->fit_audio_conditioning(tracks, audio, off, "test features", 1);
  EXPECT_EQ(model->audio_conditioning(), nullptr);
  EXPECT_THROW(model->fit_audio_conditioning(tracks, std::span(audio).subspan(1), fit.audio, "f", 1), Error);
}

}  // namespace
}  // namespace lipmotion::dynamics
