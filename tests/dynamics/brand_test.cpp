#include "dynamics/brand.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "dynamics/mlpg.hpp"
#include "support/test_support.hpp"
#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

DiagonalTrajectoryModel random_trajectory_model(std::mt19937_64& rng, Eigen::Index d) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> precision(0.5, 20.0);
  const Eigen::Index n = static_cast<Eigen::Index>(phonetics::kPhoneCount);
  DiagonalTrajectoryModel m;
  m.static_mean = PhoneMatrix::NullaryExpr(n, d, [&] { return normal(rng); });
  m.delta_mean = PhoneMatrix::NullaryExpr(n, d, [&] { return 0.3 * normal(rng); });
  m.static_precision = PhoneMatrix::NullaryExpr(n, d, [&] { return precision(rng); });
  m.delta_precision = PhoneMatrix::NullaryExpr(n, d, [&] { return precision(rng); });
  return m;
}

// The same objective written densely: W' P W y = W' P o over the stacked [statics; deltas].
FeatureMatrix dense_mlpg(const DiagonalTrajectoryModel& m, const std::vector<phonetics::PhoneId>& phones) {
  const auto frames = static_cast<Eigen::Index>(phones.size());
  const Eigen::Index d = m.static_mean.cols();
  FeatureMatrix y(frames, d);
  for (Eigen::Index k = 0; k < d; ++k) {
    Eigen::MatrixXd window = Eigen::MatrixXd::Zero(2 * frames - 1, frames);
    Eigen::VectorXd precision(2 * frames - 1), target(2 * frames - 1);
    for (Eigen::Index t = 0; t < frames; ++t) {
      const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
      window(t, t) = 1.0;
      precision[t] = m.static_precision(p, k);
      target[t] = m.static_mean(p, k);
      if (t > 0) {
        window(frames + t - 1, t) = 1.0;
        window(frames + t - 1, t - 1) = -1.0;
        precision[frames + t - 1] = m.delta_precision(p, k);
        target[frames + t - 1] = m.delta_mean(p, k);
      }
    }
    const Eigen::MatrixXd normal = window.transpose() * precision.asDiagonal() * window;
    y.col(k) = normal.llt().solve(window.transpose() * precision.cwiseProduct(target));
  }
  return y;
}

TEST(Mlpg, TridiagonalSolveMatchesTheDenseSolve) {
  std::mt19937_64 rng(3);
  const DiagonalTrajectoryModel m = random_trajectory_model(rng, 4);
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 80);
  const FeatureMatrix fast = TridiagonalTrajectory(m, phones).solve();
  const FeatureMatrix dense = dense_mlpg(m, phones);
  EXPECT_LT((fast - dense).cwiseAbs().maxCoeff(), 1e-10);
  // One frame: only its static term.
  const std::vector<phonetics::PhoneId> one{phonetics::PhoneId{5}};
  EXPECT_LT((TridiagonalTrajectory(m, one).solve().row(0) - m.static_mean.row(5)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Mlpg, BlockSolveWithDiagonalCovariancesMatchesTheTridiagonalOne) {
  std::mt19937_64 rng(4);
  const Eigen::Index d = 3;
  const DiagonalTrajectoryModel m = random_trajectory_model(rng, d);
  FullTrajectoryModel full;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const auto row = static_cast<Eigen::Index>(p);
    Eigen::VectorXd mean(2 * d), precision(2 * d);
    mean << m.static_mean.row(row).transpose(), m.delta_mean.row(row).transpose();
    precision << m.static_precision.row(row).transpose(), m.delta_precision.row(row).transpose();
    full.mean.push_back(mean);
    full.precision.push_back(precision.asDiagonal());
    full.static_precision.push_back(m.static_precision.row(row).transpose().asDiagonal());
  }
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 50);
  EXPECT_LT((BlockTrajectory(full, phones, d).solve() - TridiagonalTrajectory(m, phones).solve()).cwiseAbs().maxCoeff(),
            1e-10);
}

TEST(Mlpg, BlockSolveWithFullCovariancesSetsTheGradientToZero) {
  std::mt19937_64 rng(5);
  const Eigen::Index d = 2;
  std::normal_distribution<double> normal(0.0, 1.0);
  FullTrajectoryModel full;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const Eigen::MatrixXd b = Eigen::MatrixXd::NullaryExpr(2 * d, 2 * d, [&] { return normal(rng); });
    const Eigen::MatrixXd covariance = b * b.transpose() + 0.5 * Eigen::MatrixXd::Identity(2 * d, 2 * d);
    full.mean.push_back(Eigen::VectorXd::NullaryExpr(2 * d, [&] { return normal(rng); }));
    full.precision.push_back(covariance.inverse());
    full.static_precision.push_back(covariance.topLeftCorner(d, d).inverse());
  }
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 30);
  const FeatureMatrix y = BlockTrajectory(full, phones, d).solve();
  // The gradient of the objective at y, term by term.
  const auto frames = static_cast<Eigen::Index>(phones.size());
  FeatureMatrix gradient = FeatureMatrix::Zero(frames, d);
  gradient.row(0) =
      (full.static_precision[phones[0]] * (y.row(0).transpose() - full.mean[phones[0]].head(d))).transpose();
  for (Eigen::Index t = 1; t < frames; ++t) {
    const phonetics::PhoneId p = phones[static_cast<std::size_t>(t)];
    Eigen::VectorXd o(2 * d);
    o << y.row(t).transpose(), (y.row(t) - y.row(t - 1)).transpose();
    const Eigen::VectorXd g = full.precision[p] * (o - full.mean[p]);
    gradient.row(t) += (g.head(d) + g.tail(d)).transpose();
    gradient.row(t - 1) -= g.tail(d).transpose();
  }
  EXPECT_LT(gradient.cwiseAbs().maxCoeff(), 1e-9);
}

// SPTK's mlpg (Debian sptk) on the same means and variances, with the delta window (-1, 1, 0)
// (Δy_t = y_t - y_{t-1}); the first frame's delta gets zero precision (-i 1 takes precisions),
// since the paper's first frame has only its static term. SPTK's mlpg is Tokuda's
// time-recursive algorithm with a delay of -s frames (30): it emits frame t once frame t + 30 is
// read, so the input is padded with 30 frames that do not couple to the last one (delta
// precision 0), and only the first T outputs are compared.
TEST(Mlpg, MatchesSptk) {
  const std::filesystem::path sptk = "/usr/libexec/sptk/bin/mlpg";
  if (!std::filesystem::exists(sptk)) GTEST_SKIP() << "SPTK's mlpg is not installed";
  std::mt19937_64 rng(6);
  const Eigen::Index d = 3;
  const DiagonalTrajectoryModel m = random_trajectory_model(rng, d);
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 60);
  const auto dir = std::filesystem::temp_directory_path() / ("lipmotion_mlpg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream pdf(dir / "in.pdf", std::ios::binary);
    for (std::size_t t = 0; t < phones.size(); ++t) {
      const phonetics::PhoneId p = phones[t];
      std::vector<float> row;
      for (Eigen::Index k = 0; k < d; ++k) row.push_back(static_cast<float>(m.static_mean(p, k)));
      for (Eigen::Index k = 0; k < d; ++k) row.push_back(static_cast<float>(m.delta_mean(p, k)));
      for (Eigen::Index k = 0; k < d; ++k) row.push_back(static_cast<float>(m.static_precision(p, k)));
      for (Eigen::Index k = 0; k < d; ++k) row.push_back(t == 0 ? 0.0f : static_cast<float>(m.delta_precision(p, k)));
      pdf.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row.size() * sizeof(float)));
    }
    std::vector<float> padding(static_cast<std::size_t>(4 * d), 0.0f);
    std::fill_n(padding.begin() + 2 * d, d, 1.0f);  // static precision 1, delta precision 0
    for (int t = 0; t < 30; ++t)
      pdf.write(reinterpret_cast<const char*>(padding.data()),
                static_cast<std::streamsize>(padding.size() * sizeof(float)));
  }
  const std::string command = sptk.string() + " -l " + std::to_string(d) + " -d -1 1 0 -i 1 -s 30 " +
                              (dir / "in.pdf").string() + " > " + (dir / "out.raw").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(dir / "out.raw", std::ios::binary);
  std::vector<float> out(phones.size() * static_cast<std::size_t>(d));
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size() * sizeof(float)));
  ASSERT_EQ(static_cast<std::size_t>(in.gcount()), out.size() * sizeof(float));
  std::filesystem::remove_all(dir);
  const FeatureMatrix ours = TridiagonalTrajectory(m, phones).solve();
  double worst = 0.0;
  for (std::size_t t = 0; t < phones.size(); ++t)
    for (Eigen::Index k = 0; k < d; ++k)
      worst = std::max(worst, std::abs(ours(static_cast<Eigen::Index>(t), k) -
                                       out[t * static_cast<std::size_t>(d) + static_cast<std::size_t>(k)]));
  EXPECT_LT(worst, 1e-4);
}

TEST(Brand, FitsTheClosedFormMomentsAndGeneratesTheirTrajectory) {
  std::mt19937_64 rng(8);
  const testing::TrueLinearModel truth = testing::TrueLinearModel::random(rng, 8, 0.3, 0.0);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 150, 80, false, true);
  BrandModel model;
  model.fit(tracks, FitOptions{});
  // The exact closed-form answer: per phone moments of y and Δy, then the dense MLPG.
  DiagonalTrajectoryModel exact;
  PhoneMoments statics(8), deltas(8);
  for (const track::Track& track : tracks)
    for (Eigen::Index t = 0; t < track.features.rows(); ++t) {
      statics.add(track.phones[static_cast<std::size_t>(t)], track.features.row(t));
      if (t > 0)
        deltas.add(track.phones[static_cast<std::size_t>(t)], track.features.row(t) - track.features.row(t - 1));
    }
  Parents parents = model.parents();
  PhoneMatrix sv, dv;
  statics.estimate(parents, Eigen::VectorXd::Constant(8, 1e-12), exact.static_mean, sv);
  deltas.estimate(parents, Eigen::VectorXd::Constant(8, 1e-12), exact.delta_mean, dv);
  exact.static_precision = sv.cwiseInverse();
  exact.delta_precision = dv.cwiseInverse();
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 100);
  EXPECT_LT(testing::relative_rms(model.most_likely(phones, Generation::plain), dense_mlpg(exact, phones)), 0.03);
}

TEST(Brand, StreamWithLookaheadMatchesTheWholeSequenceSolve) {
  std::mt19937_64 rng(9);
  const testing::TrueLinearModel truth = testing::TrueLinearModel::random(rng, 4, 0.3, 0.0);
  BrandModel model;
  model.fit(testing::draw_tracks(truth, rng, 60, 80, false, true), FitOptions{});
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 200);
  const FeatureMatrix whole = model.most_likely(phones, Generation::plain);
  for (const std::size_t lookahead : {std::size_t{0}, std::size_t{25}}) {
    model.set_stream_lookahead(lookahead);
    auto stream = model.stream(Generation::plain);
    EXPECT_EQ(stream->latency(), lookahead);
    FeatureMatrix streamed(static_cast<Eigen::Index>(phones.size()), 4);
    Eigen::Index next = 0;
    for (std::size_t t = 0; t < phones.size(); ++t) {
      stream->push(phones[t]);
      while (stream->pop(streamed.row(next).data())) ++next;
      // A frame comes out once `lookahead` later phones are known.
      EXPECT_EQ(static_cast<std::size_t>(next), t + 1 >= lookahead ? t + 1 - lookahead : 0);
    }
    stream->finish();
    while (next < streamed.rows() && stream->pop(streamed.row(next).data())) ++next;
    ASSERT_EQ(next, streamed.rows());
    const double error = testing::relative_rms(streamed, whole);
    if (lookahead == 25)
      EXPECT_LT(error, 1e-6);
    else
      EXPECT_GT(error, 1e-3);  // no lookahead is a real approximation: the test can tell
  }
}

}  // namespace
}  // namespace lipmotion::dynamics
