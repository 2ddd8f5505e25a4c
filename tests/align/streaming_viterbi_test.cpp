// Streaming Viterbi (align/streaming_recognizer.hpp) against the offline passes: with an
// unbounded lag it decides exactly the offline Viterbi path (and, on a tiny graph, the best of
// all state paths listed by brute force); a bounded lag is respected.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "align/acoustic_model.hpp"
#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"
#include "align/streaming_recognizer.hpp"

namespace lipmotion::align {
namespace {

// Node log-likelihoods as the offline passes take them: one column per node.
Emissions node_emissions(const RowMatrix& node_log_likelihood) {
  Emissions e;
  e.state_log_likelihood = node_log_likelihood;
  for (int n = 0; n < node_log_likelihood.cols(); ++n) {
    e.used_states.push_back(n);
    e.column_of_node.push_back(n);
  }
  return e;
}

std::vector<DecodedSegment> stream_decode(const HmmGraph& graph, const RowMatrix& emissions, int lag,
                                          const std::function<void(const StreamingViterbi&)>& after_step = {}) {
  StreamingViterbi viterbi(graph, lag);
  std::vector<DecodedSegment> decided;
  for (Eigen::Index t = 0; t < emissions.rows(); ++t) {
    viterbi.step({emissions.row(t).data(), static_cast<std::size_t>(emissions.cols())}, decided);
    if (after_step) after_step(viterbi);
  }
  viterbi.finish(decided);
  return decided;
}

void expect_same_segments(const std::vector<DecodedSegment>& a, const std::vector<DecodedSegment>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].segment.phone, b[i].segment.phone) << i;
    EXPECT_EQ(a[i].first_frame, b[i].first_frame) << i;
    EXPECT_EQ(a[i].end_frame, b[i].end_frame) << i;
  }
}

// A loop of two phones (AH, B) and SIL, any order, over random 2-D Gaussians: small enough
// that every state path of 7 frames can be listed.
struct TinyLoop {
  AcousticModel model;
  HmmGraph graph;
  explicit TinyLoop(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uniform(0.2, 1.0);
    model = AcousticModel::prototype(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), Eigen::Vector2d::Constant(0.01));
    for (PhoneHmm& hmm : model.hmms)
      for (Eigen::Index r = 1; r + 1 < hmm.transitions.rows(); ++r) {
        for (Eigen::Index c = 1; c < hmm.transitions.cols(); ++c)
          if (hmm.transitions(r, c) > 0.0) hmm.transitions(r, c) = uniform(rng);
        hmm.transitions.row(r) /= hmm.transitions.row(r).sum();
      }
    model.phone_bigram = Eigen::MatrixXd::Constant(kBigramSize, kBigramSize, kLogZero);
    const std::vector<int> phones = {phonetics::kSilence, 2, 6};
    for (int p : phones) {
      model.phone_bigram(kSentenceBoundary, p) = std::log(uniform(rng));
      model.phone_bigram(p, kSentenceBoundary) = std::log(uniform(rng));
      for (int q : phones) model.phone_bigram(p, q) = std::log(uniform(rng));
    }
    graph = build_phone_loop(model);
  }
};

// The best state path by listing every one: log-probability of initial arc, arcs, final arc and
// emissions (the best arc when junctions give several between two nodes). Without `to_an_end`,
// the best path that may go on (no final arc).
double brute_force_best(const HmmGraph& graph, const RowMatrix& e, std::vector<int>& best_path, bool to_an_end = true) {
  const int N = graph.node_count();
  const auto T = static_cast<int>(e.rows());
  Eigen::MatrixXd arc = Eigen::MatrixXd::Constant(N, N, kLogZero);
  Eigen::VectorXd initial = Eigen::VectorXd::Constant(N, kLogZero), final_ = initial;
  for (const GraphArc& a : graph.arcs) arc(a.from, a.to) = std::max(arc(a.from, a.to), a.log_prob);
  for (const GraphArc& a : graph.initial_arcs) initial[a.to] = std::max(initial[a.to], a.log_prob);
  for (const GraphArc& a : graph.final_arcs) final_[a.from] = std::max(final_[a.from], a.log_prob);
  double best = kLogZero;
  std::vector<int> path(static_cast<std::size_t>(T));
  std::function<void(int, double)> extend = [&](int t, double so_far) {
    if (so_far == kLogZero) return;
    if (t == T) {
      const double total = so_far + (to_an_end ? final_[path.back()] : 0.0);
      if (total > best) best = total, best_path = path;
      return;
    }
    for (int n = 0; n < N; ++n) {
      path[static_cast<std::size_t>(t)] = n;
      extend(t + 1, so_far + (t == 0 ? initial[n] : arc(path[static_cast<std::size_t>(t - 1)], n)) + e(t, n));
    }
  };
  extend(0, 0.0);
  return best;
}

TEST(StreamingViterbi, UnboundedLagDecidesTheBruteForceBestPath) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const TinyLoop loop(seed);
    const int N = loop.graph.node_count();
    ASSERT_LE(N, 9);
    std::mt19937 rng(100 + seed);
    std::normal_distribution<double> normal(0.0, 2.0);
    const RowMatrix e = RowMatrix::NullaryExpr(7, N, [&]() { return normal(rng); });
    std::vector<int> best_path;
    ASSERT_GT(brute_force_best(loop.graph, e, best_path), kLogZero);
    ViterbiWorkspace workspace;
    const Emissions emissions = node_emissions(e);
    const ViterbiPath offline = viterbi(loop.graph, emissions, workspace);
    EXPECT_EQ(offline.nodes, best_path) << seed;
    const std::vector<DecodedSegment> live = stream_decode(loop.graph, e, 100);
    // The brute-force path's segments: a phone starts where the node's segment changes or the
    // path re-enters a segment (the offline path records which).
    expect_same_segments(live, decode(loop.graph, emissions, workspace, {}).segments);
    ASSERT_EQ(live.back().end_frame, 7);
    std::vector<phonetics::PhoneId> live_phones;
    for (const DecodedSegment& s : live)
      live_phones.insert(live_phones.end(), static_cast<std::size_t>(s.end_frame - s.first_frame), s.segment.phone);
    for (std::size_t t = 0; t < best_path.size(); ++t)
      EXPECT_EQ(live_phones[t], loop.graph.segments[loop.graph.nodes[best_path[t]].segment].phone)
          << seed << " frame " << t;
  }
}

TEST(StreamingViterbi, TheBestPathSoFarIsTheBruteForceBestOfThePrefix) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const TinyLoop loop(seed);
    const int N = loop.graph.node_count();
    std::mt19937 rng(200 + seed);
    std::normal_distribution<double> normal(0.0, 2.0);
    const RowMatrix e = RowMatrix::NullaryExpr(7, N, [&]() { return normal(rng); });
    for (const int lag : {1, 100}) {
      StreamingViterbi viterbi(loop.graph, lag);
      std::vector<DecodedSegment> decided;
      std::vector<int> nodes;
      for (Eigen::Index t = 0; t < e.rows(); ++t) {
        viterbi.step({e.row(t).data(), static_cast<std::size_t>(N)}, decided);
        viterbi.best_path(t, nodes);
        ASSERT_EQ(static_cast<std::int64_t>(nodes.size()), t + 1 - viterbi.decided_frames()) << seed << " " << t;
        if (lag == 100) {
          // Nothing forced: the best path so far is the best of all the prefix's state paths.
          std::vector<int> best;
          ASSERT_GT(brute_force_best(loop.graph, e.topRows(t + 1), best, false), kLogZero);
          for (std::size_t i = 0; i < nodes.size(); ++i)
            EXPECT_EQ(nodes[i], best[static_cast<std::size_t>(viterbi.decided_frames()) + i]) << seed << " frame " << t;
        }
        // Asking for frames before the decided ones or beyond the newest gives nothing.
        viterbi.best_path(viterbi.decided_frames() - 1, nodes);
        EXPECT_TRUE(nodes.empty());
        viterbi.best_path(t + 1, nodes);
        EXPECT_TRUE(nodes.empty());
      }
    }
  }
}

// A GRID-sized phone loop: 41 phones over random 39-D features, 300 frames.
struct RandomProblem {
  AcousticModel model;
  HmmGraph graph;
  RowMatrix emissions;
  RandomProblem() {
    constexpr int D = 39;
    std::mt19937 rng(11);
    std::normal_distribution<double> normal;
    model = AcousticModel::prototype(Eigen::VectorXd::Zero(D), Eigen::VectorXd::Ones(D),
                                     Eigen::VectorXd::Constant(D, 0.01));
    for (DiagonalGmm& g : model.states) {
      g.weights = Eigen::VectorXd::Constant(4, 0.25);
      g.means = RowMatrix::NullaryExpr(4, D, [&]() { return normal(rng); });
      g.variances = RowMatrix::Constant(4, D, 1.0);
    }
    graph = build_phone_loop(model);
    // Features drawn from a few states in runs, so that paths agree for a while and then differ.
    RowMatrix features(300, D);
    for (Eigen::Index t = 0; t < 300; ++t) {
      const DiagonalGmm& g = model.states[static_cast<std::size_t>((t / 12) * 7 % model.states.size())];
      for (Eigen::Index d = 0; d < D; ++d) features(t, d) = g.means(0, d) + 0.7 * normal(rng);
    }
    Emissions e;
    compute_emissions(StateScorer(model), graph, features, e);
    emissions.resize(300, graph.node_count());
    for (int n = 0; n < graph.node_count(); ++n) emissions.col(n) = e.state_log_likelihood.col(e.column_of_node[n]);
  }
};

TEST(StreamingViterbi, UnboundedLagEqualsOfflineViterbiAndDecidesEarly) {
  const RandomProblem p;
  ViterbiWorkspace workspace;
  const Decoding offline = decode(p.graph, node_emissions(p.emissions), workspace, {});
  ASSERT_TRUE(offline.found);
  std::int64_t decided_before_end = 0;
  const auto live = stream_decode(p.graph, p.emissions, 1000, [&](const StreamingViterbi& v) {
    decided_before_end = v.decided_frames();
    EXPECT_EQ(v.forced_decisions(), 0);
  });
  expect_same_segments(live, offline.segments);
  // Partial traceback decided most of the path before the input ended.
  EXPECT_GT(decided_before_end, 200);
}

TEST(StreamingViterbi, BoundedLagIsRespected) {
  const RandomProblem p;
  ViterbiWorkspace workspace;
  const Decoding offline = decode(p.graph, node_emissions(p.emissions), workspace, {});
  for (const int lag : {1, 3, 10, 40}) {
    std::int64_t forced = 0;
    const auto live = stream_decode(p.graph, p.emissions, lag, [&](const StreamingViterbi& v) {
      EXPECT_LE(v.frames() - v.decided_frames(), lag);
      forced = v.forced_decisions();
    });
    // The segments tile the frames in order.
    ASSERT_FALSE(live.empty());
    EXPECT_EQ(live.front().first_frame, 0);
    EXPECT_EQ(live.back().end_frame, 300);
    for (std::size_t i = 1; i < live.size(); ++i) EXPECT_EQ(live[i].first_frame, live[i - 1].end_frame);
    if (lag == 1) {
      EXPECT_GT(forced, 0);
    }
    // A larger lag forces less and agrees with offline more; at 40 frames nearly always.
    if (lag == 40) {
      std::size_t same = 0;
      for (const DecodedSegment& s : live)
        same += std::any_of(offline.segments.begin(), offline.segments.end(), [&](const DecodedSegment& o) {
          return o.first_frame == s.first_frame && o.end_frame == s.end_frame && o.segment.phone == s.segment.phone;
        });
      EXPECT_GE(same, offline.segments.size() * 9 / 10);
    }
  }
}
}  // namespace
}  // namespace lipmotion::align
