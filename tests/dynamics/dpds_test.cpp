#include "dynamics/dpds.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "dynamics/hmm.hpp"
#include "support/test_support.hpp"
#include "synthetic.hpp"
#include "track/track_io.hpp"

namespace lipmotion::dynamics {
namespace {

using testing::TrueLinearModel;

Parents every_phone_fitted() {
  Parents parents;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) parents[p] = static_cast<phonetics::PhoneId>(p);
  return parents;
}

// A small problem: 3 dimensions, all 41 phones, 40 short tracks.
struct SmallProblem {
  SmallProblem(bool per_phone_output = false, double regularisation = FitOptions{}.regularisation) {
    std::mt19937_64 rng(7);
    truth = TrueLinearModel::random(rng, 3, 0.3, 0.0);
    tracks = testing::draw_tracks(truth, rng, 40, 60, false, true);
    options.per_phone_output_noise = per_phone_output;
    options.min_first_frames = 3;
    options.regularisation = regularisation;
  }
  // Parameters profiled at a = scale * the true a.
  DpdsParameters profiled(const DpdsObjective& objective, double scale) const {
    DpdsParameters p;
    objective.initial_variances(p);
    objective.profile(truth.a * scale, p);
    return p;
  }
  TrueLinearModel truth;
  std::vector<track::Track> tracks;
  FitOptions options;
};

// Without the prior the objective is eq. 1 alone; with a strong one (λ = 50) the prior's part of
// the gradient is large, so a wrong formula for either part shows.
TEST(DpdsObjective, GradientMatchesFiniteDifferencesWithAndWithoutThePrior) {
  PhoneMatrix unregularised;
  for (const double regularisation : {0.0, 50.0}) {
    SmallProblem problem(false, regularisation);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    DpdsParameters p = problem.profiled(objective, 0.8);
    if (regularisation == 0.0) {
      EXPECT_EQ(objective.log_prior(p), 0.0);
      EXPECT_EQ(objective.objective(p), objective.log_likelihood(p));
    }
    // Move mu, nu away from their optimum so that the partial gradient is not the profile's.
    p.nu.array() += 0.05;
    const PhoneMatrix analytic = objective.gradient_a(p);
    double largest = 0.0;
    for (const phonetics::PhoneId phone :
         {phonetics::PhoneId{0}, phonetics::PhoneId{7}, phonetics::kSilence, phonetics::PhoneId{22}}) {
      for (Eigen::Index k = 0; k < 3; ++k) {
        const double h = 1e-6;
        DpdsParameters plus = p, minus = p;
        plus.a(phone, k) += h;
        minus.a(phone, k) -= h;
        const double numeric = (objective.objective(plus) - objective.objective(minus)) / (2 * h);
        EXPECT_NEAR(analytic(phone, k), numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
            << regularisation << " " << phonetics::phone_name(phone) << " " << k;
        largest = std::max(largest, std::abs(numeric));
      }
    }
    EXPECT_GT(largest, 1.0);  // the check is not vacuous
    if (regularisation == 0.0) {
      unregularised = analytic;
    } else {
      // The prior moved mu, nu and changed the gradient materially.
      EXPECT_GT((analytic - unregularised).cwiseAbs().maxCoeff(), 1.0);
    }
  }
}

TEST(DpdsObjective, NormalEquationsGiveTheExactMaximumInMuAndNu) {
  for (const auto& [per_phone, regularisation] : {std::pair{false, 1.0}, {true, 1.0}, {false, 50.0}}) {
    SmallProblem problem(per_phone, regularisation);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    const DpdsParameters p = problem.profiled(objective, 1.0);
    // eq. 1 and the prior are quadratic in mu and nu: central differences are exact up to rounding.
    for (const phonetics::PhoneId phone : {phonetics::PhoneId{3}, phonetics::kSilence, phonetics::PhoneId{30}}) {
      for (Eigen::Index k = 0; k < 3; ++k) {
        for (PhoneMatrix DpdsParameters::*field : {&DpdsParameters::mu, &DpdsParameters::nu}) {
          if (field == &DpdsParameters::mu && phone != phonetics::kSilence) continue;  // only SIL starts tracks
          const double h = 1e-3;
          DpdsParameters plus = p, minus = p;
          (plus.*field)(phone, k) += h;
          (minus.*field)(phone, k) -= h;
          const double slope = (objective.objective(plus) - objective.objective(minus)) / (2 * h);
          const double curvature =
              (objective.objective(plus) + objective.objective(minus) - 2 * objective.objective(p)) / (h * h);
          ASSERT_LT(curvature, 0.0);
          // The Newton step to the maximum along this coordinate is negligible (the alternation
          // with the variances stops on the objective's change, leaving mu, nu within ~1e-7).
          EXPECT_LT(std::abs(slope / curvature), 1e-6)
              << per_phone << " " << regularisation << " " << phonetics::phone_name(phone) << " " << k;
        }
      }
    }
    // And the variances are the maximisers given the residuals (none is at its floor here).
    for (const Eigen::Index k : {0, 2}) {
      const double h = 1e-4;
      DpdsParameters plus = p, minus = p;
      plus.output_var.col(k) *= std::exp(h);
      minus.output_var.col(k) *= std::exp(-h);
      const double slope = (objective.objective(plus) - objective.objective(minus)) / (2 * h);
      EXPECT_NEAR(slope, 0.0, 1e-4) << per_phone << " " << regularisation;
    }
  }
}

TEST(DpdsObjective, ProfileGradientIsThePartialGradientAtTheOptimum) {
  for (const auto& [per_phone, regularisation] : {std::pair{false, 1.0}, {true, 1.0}, {false, 50.0}}) {
    SmallProblem problem(per_phone, regularisation);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    DpdsParameters p;
    objective.initial_variances(p);
    const PhoneMatrix a = problem.truth.a * 0.7;
    objective.profile(a, p);
    const PhoneMatrix analytic = objective.gradient_a(p);
    for (const phonetics::PhoneId phone : {phonetics::PhoneId{1}, phonetics::PhoneId{12}, phonetics::kSilence}) {
      for (Eigen::Index k = 0; k < 3; ++k) {
        const double h = 1e-5;
        PhoneMatrix plus = a, minus = a;
        plus(phone, k) += h;
        minus(phone, k) -= h;
        DpdsParameters scratch = p;
        const double up = objective.profile(plus, scratch);
        scratch = p;
        const double down = objective.profile(minus, scratch);
        const double numeric = (up - down) / (2 * h);
        EXPECT_NEAR(analytic(phone, k), numeric, 1e-4 * std::max(1.0, std::abs(numeric)))
            << per_phone << " " << regularisation << " " << phonetics::phone_name(phone) << " " << k;
      }
    }
  }
}

TEST(DpdsObjective, ProfileMatchesTheObjectiveOfItsParameters) {
  SmallProblem problem;
  const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
  DpdsParameters p;
  objective.initial_variances(p);
  const double profile = objective.profile(problem.truth.a, p);
  EXPECT_NEAR(profile, objective.objective(p), 1e-8 * std::abs(profile));
  EXPECT_LT(objective.log_prior(p), 0.0);
}

class DpdsRecovery : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::mt19937_64 rng(2024);
    truth_ = new TrueLinearModel(TrueLinearModel::random(rng, 32, 0.3, 0.0));
    const std::vector<track::Track> tracks = testing::draw_tracks(*truth_, rng, 250, 90, false, true);
    model_ = new DpdsModel();
    model_->fit(tracks, FitOptions{});
    test_rng_ = new std::mt19937_64(99);
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete model_;
    delete test_rng_;
  }
  static TrueLinearModel* truth_;
  static DpdsModel* model_;
  static std::mt19937_64* test_rng_;
};
TrueLinearModel* DpdsRecovery::truth_ = nullptr;
DpdsModel* DpdsRecovery::model_ = nullptr;
std::mt19937_64* DpdsRecovery::test_rng_ = nullptr;

TEST_F(DpdsRecovery, GeneratesUnseenSequencesWithinFivePercentOfTheTrueMean) {
  EXPECT_LT(testing::worst_generation_error(*model_, *truth_, *test_rng_, 10), 0.05);
}

TEST_F(DpdsRecovery, RecoversTheTransitionsAndNoise) {
  const LinearChain& chain = model_->chain();
  // Speech phones have ~500 frames each here: their a are well determined.
  const double a_error = (chain.a.topRows(39) - truth_->a.topRows(39)).cwiseAbs().maxCoeff();
  EXPECT_LT(a_error, 0.2);
  const double a_rms = std::sqrt((chain.a.topRows(39) - truth_->a.topRows(39)).array().square().mean());
  EXPECT_LT(a_rms, 0.02);
  const Eigen::ArrayXd r_ratio = chain.output_var.row(0).array() / truth_->output_var.row(0).array();
  EXPECT_LT((r_ratio - 1.0).abs().maxCoeff(), 0.05);
}

}  // namespace
}  // namespace lipmotion::dynamics

namespace lipmotion::dynamics {
namespace {

std::vector<Eigen::MatrixXd> coupled_transitions(std::mt19937_64& rng, const PhoneMatrix& diagonal, double coupling) {
  std::normal_distribution<double> normal(0.0, coupling);
  std::vector<Eigen::MatrixXd> a;
  for (Eigen::Index p = 0; p < diagonal.rows(); ++p) {
    Eigen::MatrixXd m = Eigen::MatrixXd::NullaryExpr(diagonal.cols(), diagonal.cols(), [&] { return normal(rng); });
    m.diagonal() = diagonal.row(p).transpose();
    a.push_back(m);
  }
  return a;
}

TEST(DpdsFullTransitions, AdjointGradientMatchesFiniteDifferencesAndEquationTwo) {
  for (const double regularisation : {0.0, 50.0}) {
    SmallProblem problem(false, regularisation);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    DpdsParameters p = problem.profiled(objective, 0.8);
    // With diagonal matrices the adjoint's diagonal is eq. 2's gradient.
    for (Eigen::Index n = 0; n < p.a.rows(); ++n) p.a_full.push_back(p.a.row(n).transpose().asDiagonal());
    std::vector<Eigen::MatrixXd> d_a;
    PhoneMatrix d_mu, d_nu;
    objective.full_gradient(p, d_a, d_mu, d_nu);
    const PhoneMatrix forward = objective.gradient_a(p);
    for (std::size_t n = 0; n < phonetics::kPhoneCount; ++n)
      EXPECT_LT((d_a[n].diagonal().transpose() - forward.row(static_cast<Eigen::Index>(n))).cwiseAbs().maxCoeff(),
                1e-8);
    // Off the diagonal, and for mu and nu, against central differences of the objective.
    std::mt19937_64 rng(5);
    p.a_full = coupled_transitions(rng, p.a, 0.1);
    p.nu.array() += 0.05;
    objective.full_gradient(p, d_a, d_mu, d_nu);
    const auto numeric = [&](const std::function<double&(DpdsParameters&)>& entry) {
      const double h = 1e-6;
      DpdsParameters plus = p, minus = p;
      entry(plus) += h;
      entry(minus) -= h;
      return (objective.objective(plus) - objective.objective(minus)) / (2 * h);
    };
    for (const phonetics::PhoneId phone : {phonetics::PhoneId{2}, phonetics::kSilence, phonetics::PhoneId{17}}) {
      for (const auto& entry : {std::pair<Eigen::Index, Eigen::Index>{0, 1}, {2, 0}, {1, 1}}) {
        const Eigen::Index i = entry.first, j = entry.second;  // named, not bound: lambdas capture them
        const double n = numeric([&](DpdsParameters& q) -> double& { return q.a_full[phone](i, j); });
        EXPECT_NEAR(d_a[phone](i, j), n, 1e-5 * std::max(1.0, std::abs(n))) << regularisation;
      }
      const double nu = numeric([&](DpdsParameters& q) -> double& { return q.nu(phone, 1); });
      EXPECT_NEAR(d_nu(phone, 1), nu, 1e-5 * std::max(1.0, std::abs(nu))) << regularisation;
    }
    const double mu = numeric([&](DpdsParameters& q) -> double& { return q.mu(phonetics::kSilence, 2); });
    EXPECT_NEAR(d_mu(phonetics::kSilence, 2), mu, 1e-5 * std::max(1.0, std::abs(mu))) << regularisation;
  }
}

TEST(DpdsFullTransitions, RecoverACoupledSystemThatTheDiagonalModelCannot) {
  std::mt19937_64 rng(31);
  TrueLinearModel truth = TrueLinearModel::random(rng, 4, 0.2, 0.0);
  truth.a *= 0.8;  // keeps the coupled matrices stable
  const std::vector<Eigen::MatrixXd> a_full = coupled_transitions(rng, truth.a, 0.15);
  // Tracks from the coupled system: x_t = A x_{t-1} + nu, y = x + noise.
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto mean = [&](const std::vector<phonetics::PhoneId>& phones) {
    FeatureMatrix x(static_cast<Eigen::Index>(phones.size()), 4);
    x.row(0) = truth.mu.row(phones[0]);
    for (std::size_t t = 1; t < phones.size(); ++t)
      x.row(static_cast<Eigen::Index>(t)) =
          (a_full[phones[t]] * x.row(static_cast<Eigen::Index>(t - 1)).transpose()).transpose() +
          truth.nu.row(phones[t]);
    return x;
  };
  std::vector<track::Track> tracks;
  for (int i = 0; i < 150; ++i) {
    track::Track track;
    track.phones = testing::random_phones(rng, 90);
    track.features = mean(track.phones);
    for (Eigen::Index t = 0; t < track.features.rows(); ++t)
      for (Eigen::Index k = 0; k < 4; ++k) track.features(t, k) += 0.2 * normal(rng);
    tracks.push_back(track);
  }
  const auto error = [&](const DpdsModel& model) {
    std::mt19937_64 test_rng(32);
    double worst = 0.0;
    for (int i = 0; i < 5; ++i) {
      const std::vector<phonetics::PhoneId> phones = testing::random_phones(test_rng, 120);
      worst = std::max(worst, testing::relative_rms(model.most_likely(phones, Generation::plain), mean(phones)));
    }
    return worst;
  };
  DpdsModel diagonal, full;
  diagonal.fit(tracks, FitOptions{});
  FitOptions options;
  options.full_transition = true;
  full.fit(tracks, options);
  EXPECT_TRUE(full.chain().full());
  EXPECT_LT(error(full), 0.05);
  EXPECT_GT(error(diagonal), 2.0 * error(full));
}

}  // namespace
}  // namespace lipmotion::dynamics

namespace lipmotion::dynamics {
namespace {

// Real faces (the embedded GRID tracks, 32 AAM parameters), very little data: two tracks, 150
// frames in which a dozen phones have 10 frames or more. Each phone's a, mu, nu then rest on a
// handful of short runs; with a near 1 the normal equations in (mu, nu) are ill-conditioned.
class DpdsOnATinyRealTrainingSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(lipmotion::testing::sample_dir() / "tracks"))
      if (entry.path().string().ends_with(".track.csv")) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (std::size_t i = 0; i < 7; ++i) (i < 2 ? training_ : held_out_).push_back(track::read_track(files[i]));
  }
  static void TearDownTestSuite() {
    training_.clear();
    held_out_.clear();
  }

  // The largest distance, in standard deviations of the training frames, between a fitted
  // phone's first-frame mean or stationary mean nu / (1 - a) and the phone's mean face.
  static double worst_mean_distance(const DpdsModel& dpds, const HmmModel& hmm) {
    FeatureMatrix all(0, training_.front().dim());
    for (const track::Track& track : training_) {
      all.conservativeResize(all.rows() + track.features.rows(), Eigen::NoChange);
      all.bottomRows(track.features.rows()) = track.features;
    }
    const Eigen::RowVectorXd sd = ((all.rowwise() - all.colwise().mean()).array().square().colwise().mean()).sqrt();
    const LinearChain& chain = dpds.chain();
    double worst = 0.0;
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
      if (static_cast<std::size_t>(dpds.parents()[p]) != p) continue;
      const auto phone = static_cast<phonetics::PhoneId>(p);
      const Eigen::RowVectorXd face = hmm.most_likely(std::vector<phonetics::PhoneId>{phone}, Generation::plain).row(0);
      const Eigen::RowVectorXd stationary = chain.nu.row(phone).array() / (1.0 - chain.a.row(phone).array());
      worst = std::max({worst, ((stationary - face).array() / sd.array()).abs().maxCoeff(),
                        ((chain.mu.row(phone) - face).array() / sd.array()).abs().maxCoeff()});
    }
    return worst;
  }

  // RMS error of the most likely trajectories on the held-out tracks, relative to their spread.
  static double held_out_error(const DynamicsModel& model) {
    double squared = 0.0, spread = 0.0;
    for (const track::Track& track : held_out_) {
      const FeatureMatrix generated = model.most_likely(track.phones);
      squared += (generated - track.features).array().square().sum();
      spread += (track.features.rowwise() - track.features.colwise().mean()).array().square().sum();
    }
    return std::sqrt(squared / spread);
  }

  static std::vector<track::Track> training_, held_out_;
};
std::vector<track::Track> DpdsOnATinyRealTrainingSet::training_;
std::vector<track::Track> DpdsOnATinyRealTrainingSet::held_out_;

TEST_F(DpdsOnATinyRealTrainingSet, WithoutThePriorTheMeansBlowUpWithItTheyStayNearTheMeanFace) {
  HmmModel hmm;
  hmm.fit(training_, FitOptions{});
  FitOptions unregularised;
  unregularised.regularisation = 0.0;
  DpdsModel wild, regularised;
  wild.fit(training_, unregularised);
  regularised.fit(training_, FitOptions{});
  // Maximum likelihood alone: a first-frame or stationary mean hundreds of standard deviations
  // from the phone's frames (N's mu is about -3000 where the features lie within ±25).
  EXPECT_GT(worst_mean_distance(wild, hmm), 50.0);
  // With the default prior every mean stays within a few standard deviations of the mean face,
  // and the held-out trajectories are about as good as the mean faces' (the hmm's), the best
  // that 150 frames allow.
  EXPECT_LT(worst_mean_distance(regularised, hmm), 5.0);
  const double error = held_out_error(regularised);
  EXPECT_TRUE(std::isfinite(error));
  EXPECT_LT(error, 1.1 * held_out_error(hmm));
  EXPECT_LT(error, held_out_error(wild));
}

}  // namespace
}  // namespace lipmotion::dynamics
