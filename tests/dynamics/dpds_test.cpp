#include "dynamics/dpds.hpp"

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

using testing::TrueLinearModel;

Parents every_phone_fitted() {
  Parents parents;
  for (std::size_t p = 0; p < kPhoneCount; ++p) parents[p] = static_cast<PhoneId>(p);
  return parents;
}

// A small problem: 3 dimensions, all 41 phones, 40 short tracks.
struct SmallProblem {
  SmallProblem(bool per_phone_output = false) {
    std::mt19937_64 rng(7);
    truth = TrueLinearModel::random(rng, 3, 0.3, 0.0);
    tracks = testing::draw_tracks(truth, rng, 40, 60, false, true);
    options.per_phone_output_noise = per_phone_output;
    options.min_first_frames = 3;
  }
  TrueLinearModel truth;
  std::vector<Track> tracks;
  FitOptions options;
};

TEST(DpdsObjective, GradientOfEquationOneMatchesFiniteDifferences) {
  SmallProblem problem;
  const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
  DpdsParameters p;
  objective.initial_variances(p);
  objective.profile(problem.truth.a * 0.8, p);
  // Move mu, nu away from their optimum so that the partial gradient is not the profile's.
  p.nu.array() += 0.05;
  const PhoneMatrix analytic = objective.gradient_a(p);
  double largest = 0.0;
  for (const PhoneId phone : {PhoneId{0}, PhoneId{7}, kSilence, PhoneId{22}}) {
    for (Eigen::Index k = 0; k < 3; ++k) {
      const double h = 1e-6;
      DpdsParameters plus = p, minus = p;
      plus.a(phone, k) += h;
      minus.a(phone, k) -= h;
      const double numeric = (objective.log_likelihood(plus) - objective.log_likelihood(minus)) / (2 * h);
      EXPECT_NEAR(analytic(phone, k), numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << phone_name(phone) << " " << k;
      largest = std::max(largest, std::abs(numeric));
    }
  }
  EXPECT_GT(largest, 1.0);  // the check is not vacuous
}

TEST(DpdsObjective, NormalEquationsGiveTheExactMaximumInMuAndNu) {
  for (const bool per_phone : {false, true}) {
    SmallProblem problem(per_phone);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    DpdsParameters p;
    objective.initial_variances(p);
    objective.profile(problem.truth.a, p);
    // eq. 1 is quadratic in mu and nu: central differences are exact up to rounding.
    for (const PhoneId phone : {PhoneId{3}, kSilence, PhoneId{30}}) {
      for (Eigen::Index k = 0; k < 3; ++k) {
        for (PhoneMatrix DpdsParameters::*field : {&DpdsParameters::mu, &DpdsParameters::nu}) {
          if (field == &DpdsParameters::mu && phone != kSilence) continue;  // only SIL starts tracks
          const double h = 1e-3;
          DpdsParameters plus = p, minus = p;
          (plus.*field)(phone, k) += h;
          (minus.*field)(phone, k) -= h;
          const double slope = (objective.log_likelihood(plus) - objective.log_likelihood(minus)) / (2 * h);
          const double curvature =
              (objective.log_likelihood(plus) + objective.log_likelihood(minus) - 2 * objective.log_likelihood(p)) / (h * h);
          ASSERT_LT(curvature, 0.0);
          // The Newton step to the maximum along this coordinate is negligible.
          EXPECT_LT(std::abs(slope / curvature), 1e-7) << per_phone << " " << phone_name(phone) << " " << k;
        }
      }
    }
    // And the variances are the maximisers given the residuals (none is at its floor here).
    for (const Eigen::Index k : {0, 2}) {
      const double h = 1e-4;
      DpdsParameters plus = p, minus = p;
      plus.output_var.col(k) *= std::exp(h);
      minus.output_var.col(k) *= std::exp(-h);
      const double slope = (objective.log_likelihood(plus) - objective.log_likelihood(minus)) / (2 * h);
      EXPECT_NEAR(slope, 0.0, 1e-4) << per_phone;
    }
  }
}

TEST(DpdsObjective, ProfileGradientIsThePartialGradientAtTheOptimum) {
  for (const bool per_phone : {false, true}) {
    SmallProblem problem(per_phone);
    const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
    DpdsParameters p;
    objective.initial_variances(p);
    const PhoneMatrix a = problem.truth.a * 0.7;
    objective.profile(a, p);
    const PhoneMatrix analytic = objective.gradient_a(p);
    for (const PhoneId phone : {PhoneId{1}, PhoneId{12}, kSilence}) {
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
            << per_phone << " " << phone_name(phone) << " " << k;
      }
    }
  }
}

TEST(DpdsObjective, ProfileMatchesTheLikelihoodOfItsParameters) {
  SmallProblem problem;
  const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
  DpdsParameters p;
  objective.initial_variances(p);
  const double profile = objective.profile(problem.truth.a, p);
  EXPECT_NEAR(profile, objective.log_likelihood(p), 1e-8 * std::abs(profile));
}

class DpdsRecovery : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::mt19937_64 rng(2024);
    truth_ = new TrueLinearModel(TrueLinearModel::random(rng, 32, 0.3, 0.0));
    const std::vector<Track> tracks = testing::draw_tracks(*truth_, rng, 250, 90, false, true);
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
