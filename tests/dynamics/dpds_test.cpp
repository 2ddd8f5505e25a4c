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
  SmallProblem problem;
  const DpdsObjective objective(problem.tracks, every_phone_fitted(), problem.options);
  DpdsParameters p;
  objective.initial_variances(p);
  objective.profile(problem.truth.a * 0.8, p);
  // With diagonal matrices the adjoint's diagonal is eq. 2's gradient.
  for (Eigen::Index n = 0; n < p.a.rows(); ++n) p.a_full.push_back(p.a.row(n).transpose().asDiagonal());
  std::vector<Eigen::MatrixXd> d_a;
  PhoneMatrix d_mu, d_nu;
  objective.full_gradient(p, d_a, d_mu, d_nu);
  const PhoneMatrix forward = objective.gradient_a(p);
  for (std::size_t n = 0; n < kPhoneCount; ++n)
    EXPECT_LT((d_a[n].diagonal().transpose() - forward.row(static_cast<Eigen::Index>(n))).cwiseAbs().maxCoeff(), 1e-8);
  // Off the diagonal, and for mu and nu, against central differences of eq. 1.
  std::mt19937_64 rng(5);
  p.a_full = coupled_transitions(rng, p.a, 0.1);
  p.nu.array() += 0.05;
  objective.full_gradient(p, d_a, d_mu, d_nu);
  const auto numeric = [&](const std::function<double&(DpdsParameters&)>& entry) {
    const double h = 1e-6;
    DpdsParameters plus = p, minus = p;
    entry(plus) += h;
    entry(minus) -= h;
    return (objective.log_likelihood(plus) - objective.log_likelihood(minus)) / (2 * h);
  };
  for (const PhoneId phone : {PhoneId{2}, kSilence, PhoneId{17}}) {
    for (const auto& [i, j] : {std::pair<Eigen::Index, Eigen::Index>{0, 1}, {2, 0}, {1, 1}}) {
      const double n = numeric([&](DpdsParameters& q) -> double& { return q.a_full[phone](i, j); });
      EXPECT_NEAR(d_a[phone](i, j), n, 1e-5 * std::max(1.0, std::abs(n)));
    }
    const double nu = numeric([&](DpdsParameters& q) -> double& { return q.nu(phone, 1); });
    EXPECT_NEAR(d_nu(phone, 1), nu, 1e-5 * std::max(1.0, std::abs(nu)));
  }
  const double mu = numeric([&](DpdsParameters& q) -> double& { return q.mu(kSilence, 2); });
  EXPECT_NEAR(d_mu(kSilence, 2), mu, 1e-5 * std::max(1.0, std::abs(mu)));
}

TEST(DpdsFullTransitions, RecoverACoupledSystemThatTheDiagonalModelCannot) {
  std::mt19937_64 rng(31);
  TrueLinearModel truth = TrueLinearModel::random(rng, 4, 0.2, 0.0);
  truth.a *= 0.8;  // keeps the coupled matrices stable
  const std::vector<Eigen::MatrixXd> a_full = coupled_transitions(rng, truth.a, 0.15);
  // Tracks from the coupled system: x_t = A x_{t-1} + nu, y = x + noise.
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto mean = [&](const std::vector<PhoneId>& phones) {
    FeatureMatrix x(static_cast<Eigen::Index>(phones.size()), 4);
    x.row(0) = truth.mu.row(phones[0]);
    for (std::size_t t = 1; t < phones.size(); ++t)
      x.row(static_cast<Eigen::Index>(t)) =
          (a_full[phones[t]] * x.row(static_cast<Eigen::Index>(t - 1)).transpose()).transpose() + truth.nu.row(phones[t]);
    return x;
  };
  std::vector<Track> tracks;
  for (int i = 0; i < 150; ++i) {
    Track track;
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
      const std::vector<PhoneId> phones = testing::random_phones(test_rng, 120);
      worst = std::max(worst, testing::relative_rms(model.most_likely(phones), mean(phones)));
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
