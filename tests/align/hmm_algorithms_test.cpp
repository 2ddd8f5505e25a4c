// The HMM passes against brute force: on tiny graphs every state path of a few frames can be
// listed, so the forward probability must equal the log-sum over paths, Viterbi the best path,
// and the state posteriors the share of paths through each state.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "align/acoustic_model.hpp"
#include "align/boundary_refinement.hpp"
#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"

namespace lipmotion::align {
namespace {

constexpr phonetics::PhoneId kAH = 2, kB = 6, kIY = 17;

// A model over 2-D features whose states all differ and whose transitions are uneven.
AcousticModel tiny_model(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.2, 1.0);
  AcousticModel model =
      AcousticModel::prototype(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), Eigen::Vector2d::Constant(0.01));
  for (DiagonalGmm& g : model.states) {
    g.weights = Eigen::Vector2d(0.3, 0.7);
    g.means = RowMatrix::NullaryExpr(2, 2, [&]() { return 2.0 * uniform(rng) - 1.0; });
    g.variances = RowMatrix::NullaryExpr(2, 2, [&]() { return uniform(rng); });
  }
  for (PhoneHmm& hmm : model.hmms) {
    for (Eigen::Index r = 1; r + 1 < hmm.transitions.rows(); ++r) {
      for (Eigen::Index c = 1; c < hmm.transitions.cols(); ++c)
        if (hmm.transitions(r, c) > 0.0) hmm.transitions(r, c) = uniform(rng);
      hmm.transitions.row(r) /= hmm.transitions.row(r).sum();
    }
  }
  return model;
}

// Adds a word HMM for `pronunciation` with K states per phone, its own states drawn at random,
// uneven self loops, left to right.
void add_random_word_hmm(AcousticModel& model, const std::vector<phonetics::PhoneId>& pronunciation, int K,
                         unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.2, 1.0);
  WordHmm word{pronunciation, K, {}};
  const int S = K * static_cast<int>(pronunciation.size());
  word.hmm.transitions = Eigen::MatrixXd::Zero(S + 2, S + 2);
  word.hmm.transitions(0, 1) = 1.0;
  for (int s = 1; s <= S; ++s) {
    DiagonalGmm g;
    g.weights = Eigen::VectorXd::Ones(1);
    g.means = RowMatrix::NullaryExpr(1, 2, [&]() { return 2.0 * uniform(rng) - 1.0; });
    g.variances = RowMatrix::NullaryExpr(1, 2, [&]() { return uniform(rng); });
    word.hmm.states.push_back(static_cast<int>(model.states.size()));
    model.states.push_back(g);
    word.hmm.transitions(s, s) = 0.8 * uniform(rng);
    word.hmm.transitions(s, s + 1) = 1.0 - word.hmm.transitions(s, s);
  }
  model.word_hmms.push_back(std::move(word));
  std::sort(model.word_hmms.begin(), model.word_hmms.end(),
            [](const WordHmm& a, const WordHmm& b) { return a.pronunciation < b.pronunciation; });
}

RowMatrix random_features(Eigen::Index frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  return RowMatrix::NullaryExpr(frames, 2, [&]() { return normal(rng); });
}

struct BruteForce {
  double log_total = kLogZero;
  double best = kLogZero;
  std::vector<int> best_nodes;
  RowMatrix posterior;                                     // frames x nodes
  std::vector<std::pair<std::vector<int>, double>> paths;  // nodes per frame, log-probability
};

// Lists every path of exactly T frames from the start to the end of the graph.
BruteForce enumerate_paths(const HmmGraph& graph, const Emissions& emissions) {
  const Eigen::Index T = emissions.frames();
  BruteForce result;
  std::vector<std::pair<std::vector<int>, double>> paths;
  std::vector<int> nodes;
  std::function<void(int, double)> extend = [&](int node, double log_prob) {
    nodes.push_back(node);
    log_prob += emissions.node(static_cast<Eigen::Index>(nodes.size()) - 1, node);
    if (static_cast<Eigen::Index>(nodes.size()) == T) {
      for (const GraphArc& arc : graph.final_arcs)
        if (arc.from == node) paths.emplace_back(nodes, log_prob + arc.log_prob);
    } else {
      for (const GraphArc& arc : graph.arcs)
        if (arc.from == node) extend(arc.to, log_prob + arc.log_prob);
    }
    nodes.pop_back();
  };
  for (const GraphArc& arc : graph.initial_arcs) extend(arc.to, arc.log_prob);
  for (const auto& [p, w] : paths) {
    result.log_total = log_add(result.log_total, w);
    if (w > result.best) {
      result.best = w;
      result.best_nodes = p;
    }
  }
  result.posterior = RowMatrix::Zero(T, graph.node_count());
  for (const auto& [p, w] : paths)
    for (Eigen::Index t = 0; t < T; ++t) result.posterior(t, p[t]) += std::exp(w - result.log_total);
  EXPECT_GT(paths.size(), 10u) << "the test graph should allow many paths";
  result.paths = std::move(paths);
  return result;
}

// One word of two pronunciations, another word, sp between them and optional silence around:
// alternatives, skips, tee model and silence back-transitions all take part.
class HmmAgainstBruteForce : public ::testing::TestWithParam<int> {
 protected:
  HmmGraph two_word_graph() const {
    SentenceGraphOptions options;
    options.silence_between_words = false;
    const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kAH}, {kB}}, {{kIY}}};
    return build_sentence_graph(model, words, options);
  }
  // Emissions of T random frames, drawn from `seed` and the test's parameter.
  Emissions random_emissions(const HmmGraph& graph, Eigen::Index T, unsigned seed) const {
    Emissions emissions;
    compute_emissions(scorer, graph, random_features(T, seed + static_cast<unsigned>(GetParam())), emissions);
    return emissions;
  }
  const AcousticModel model = tiny_model(static_cast<unsigned>(GetParam()));
  const StateScorer scorer{model};
};

TEST_P(HmmAgainstBruteForce, ForwardViterbiAndPosteriorsMatchEnumeration) {
  const HmmGraph graph = two_word_graph();
  const Eigen::Index T = 7;
  const Emissions emissions = random_emissions(graph, T, 7u);

  const BruteForce expected = enumerate_paths(graph, emissions);
  ForwardBackwardWorkspace fb;
  const double log_total = forward(graph, emissions, fb.alpha);
  backward(graph, emissions, fb.beta);
  EXPECT_NEAR(log_total, expected.log_total, 1e-9);
  for (Eigen::Index t = 0; t < T; ++t) {
    double sum = 0.0;
    for (int j = 0; j < graph.node_count(); ++j) {
      const double gamma = std::exp(fb.alpha(t, j) + fb.beta(t, j) - log_total);
      EXPECT_NEAR(gamma, expected.posterior(t, j), 1e-9) << "t=" << t << " node=" << j;
      sum += gamma;
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
  ViterbiWorkspace vw;
  const ViterbiPath path = viterbi(graph, emissions, vw);
  EXPECT_NEAR(path.log_prob, expected.best, 1e-9);
  EXPECT_EQ(path.nodes, expected.best_nodes);
}

INSTANTIATE_TEST_SUITE_P(Seeds, HmmAgainstBruteForce, ::testing::Values(1, 2, 3));

TEST_P(HmmAgainstBruteForce, WordHmmGraphsMatchEnumeration) {
  AcousticModel model = tiny_model(static_cast<unsigned>(GetParam()));
  add_random_word_hmm(model, {kB, kIY}, 2, 40u + static_cast<unsigned>(GetParam()));
  model.feature_config.assign(1, 'X');  // validate() wants one
  model.validate();
  const StateScorer scorer(model);
  // The first word's variant B IY comes from its word HMM, its variant AH from the phone HMM.
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kB, kIY}, {kAH}}, {{kIY}}};
  SentenceGraphOptions options;
  options.silence_between_words = false;
  const HmmGraph graph = build_sentence_graph(model, words, options);
  options.word_hmms = false;
  // Without word HMMs, B IY takes its phones' 6 states instead of the word HMM's 4.
  EXPECT_EQ(build_sentence_graph(model, words, options).node_count(), graph.node_count() + 2);
  int word_nodes = 0;
  for (const GraphNode& node : graph.nodes) {
    const Segment& segment = graph.segments[node.segment];
    if (segment.hmm < kHmmCount) continue;
    ++word_nodes;
    const WordHmm& word = model.word_hmms[segment.hmm - kHmmCount];
    const auto at = std::find(word.hmm.states.begin(), word.hmm.states.end(), node.state);
    ASSERT_NE(at, word.hmm.states.end());
    EXPECT_EQ(segment.phone, word.phone_of_state(static_cast<int>(at - word.hmm.states.begin())));
    EXPECT_EQ(segment.word, 0);
  }
  EXPECT_EQ(word_nodes, 4);
  const Eigen::Index T = 8;
  Emissions emissions;
  compute_emissions(scorer, graph, random_features(T, 17u + static_cast<unsigned>(GetParam())), emissions);
  const BruteForce expected = enumerate_paths(graph, emissions);
  ForwardBackwardWorkspace fb;
  const double log_total = forward(graph, emissions, fb.alpha);
  backward(graph, emissions, fb.beta);
  EXPECT_NEAR(log_total, expected.log_total, 1e-9);
  for (Eigen::Index t = 0; t < T; ++t)
    for (int j = 0; j < graph.node_count(); ++j)
      EXPECT_NEAR(std::exp(fb.alpha(t, j) + fb.beta(t, j) - log_total), expected.posterior(t, j), 1e-9);
  ViterbiWorkspace vw;
  const ViterbiPath path = viterbi(graph, emissions, vw);
  EXPECT_NEAR(path.log_prob, expected.best, 1e-9);
  EXPECT_EQ(path.nodes, expected.best_nodes);
}

// Each word's start (end) posterior is the share of paths on which the word's first frame is t
// (its last frame is t - 1), at every acoustic scale.
TEST_P(HmmAgainstBruteForce, WordBoundaryPosteriorsMatchEnumeration) {
  const HmmGraph graph = two_word_graph();
  const Eigen::Index T = 8;
  const Emissions emissions = random_emissions(graph, T, 29u);
  for (const double scale : {1.0, 0.05}) {
    Emissions scaled = emissions;
    scaled.state_log_likelihood *= scale;
    const BruteForce expected = enumerate_paths(graph, scaled);
    std::vector<std::vector<double>> starts(2, std::vector<double>(T + 1, 0.0)), ends = starts;
    for (const auto& [nodes, log_prob] : expected.paths) {
      const double share = std::exp(log_prob - expected.log_total);
      for (int word = 0; word < 2; ++word) {
        Eigen::Index first = -1, last = -1;
        for (Eigen::Index t = 0; t < T; ++t)
          if (graph.segments[graph.nodes[nodes[t]].segment].word == word) {
            if (first < 0) first = t;
            last = t;
          }
        ASSERT_GE(first, 0) << "every path passes every word";
        starts[word][first] += share;
        ends[word][last + 1] += share;
      }
    }
    ForwardBackwardWorkspace workspace;
    const WordBoundaryPosteriors posteriors = word_boundary_posteriors(graph, scaled, 2, workspace);
    ASSERT_EQ(posteriors.starts.size(), 2u);
    for (int word = 0; word < 2; ++word)
      for (Eigen::Index t = 0; t <= T; ++t) {
        EXPECT_NEAR(posteriors.starts[word][t], starts[word][t], 1e-9)
            << "scale " << scale << " word " << word << " t " << t;
        EXPECT_NEAR(posteriors.ends[word][t], ends[word][t], 1e-9)
            << "scale " << scale << " word " << word << " t " << t;
      }
  }
  // Too few frames for any path: no posteriors.
  Emissions short_emissions;
  compute_emissions(scorer, graph, random_features(2, 3), short_emissions);
  ForwardBackwardWorkspace workspace;
  EXPECT_TRUE(word_boundary_posteriors(graph, short_emissions, 2, workspace).starts.empty());
}

TEST(HmmAlgorithms, NoPathWhenTooFewFrames) {
  const AcousticModel model = tiny_model(4);
  const StateScorer scorer(model);
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kB, kIY}}};
  const HmmGraph graph = build_sentence_graph(model, words);
  EXPECT_EQ(graph.minimum_frames(), 6);
  Emissions emissions;
  compute_emissions(scorer, graph, random_features(5, 1), emissions);
  RowMatrix alpha;
  EXPECT_EQ(forward(graph, emissions, alpha), kLogZero);
  ViterbiWorkspace vw;
  EXPECT_TRUE(viterbi(graph, emissions, vw).nodes.empty());
}

TEST(HmmGraph, MinimumFramesCountsRequiredStates) {
  const AcousticModel model = tiny_model(5);
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kAH}}, {{kB, kIY}}};
  EXPECT_EQ(build_sentence_graph(model, words).minimum_frames(), 9);
  SentenceGraphOptions options;
  options.optional_edge_silence = false;
  // SIL's skip transition lets it pass in two frames.
  EXPECT_EQ(build_sentence_graph(model, words, options).minimum_frames(), 13);
}

TEST(HmmGraph, ViterbiPathMarksPhoneStarts) {
  AcousticModel model = tiny_model(6);
  const StateScorer scorer(model);
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kB, kIY}}};
  SentenceGraphOptions options;
  options.optional_edge_silence = false;
  const HmmGraph graph = build_sentence_graph(model, words, options);
  Emissions emissions;
  compute_emissions(scorer, graph, random_features(12, 3), emissions);
  ViterbiWorkspace vw;
  const ViterbiPath path = viterbi(graph, emissions, vw);
  ASSERT_EQ(path.nodes.size(), 12u);
  int starts = 0;
  for (std::size_t t = 0; t < path.nodes.size(); ++t) {
    if (path.starts_segment[t]) ++starts;
    if (t > 0) {
      EXPECT_EQ(path.starts_segment[t], graph.nodes[path.nodes[t]].segment != graph.nodes[path.nodes[t - 1]].segment);
    }
  }
  EXPECT_EQ(starts, 4);  // SIL B IY SIL
}

TEST(HmmGraph, WordHmmPathMarksEachOfItsPhones) {
  AcousticModel model = tiny_model(9);
  add_random_word_hmm(model, {kB, kIY, kAH}, 2, 3);
  const StateScorer scorer(model);
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kB, kIY, kAH}}};
  SentenceGraphOptions options;
  options.optional_edge_silence = false;
  const HmmGraph graph = build_sentence_graph(model, words, options);
  EXPECT_EQ(graph.minimum_frames(), 2 + 6 + 2);  // SIL by its skip, 2 states per phone, SIL
  Emissions emissions;
  compute_emissions(scorer, graph, random_features(16, 5), emissions);
  ViterbiWorkspace vw;
  const ViterbiPath path = viterbi(graph, emissions, vw);
  ASSERT_EQ(path.nodes.size(), 16u);
  std::vector<phonetics::PhoneId> phones;
  for (std::size_t t = 0; t < path.nodes.size(); ++t) {
    const int segment = graph.nodes[path.nodes[t]].segment;
    if (t > 0) {
      EXPECT_EQ(path.starts_segment[t], segment != graph.nodes[path.nodes[t - 1]].segment);
    }
    if (path.starts_segment[t]) phones.push_back(graph.segments[segment].phone);
  }
  EXPECT_EQ(phones, (std::vector<phonetics::PhoneId>{phonetics::kSilence, kB, kIY, kAH, phonetics::kSilence}));
}

TEST(Emissions, MatchDirectGaussianMixtureDensity) {
  const AcousticModel model = tiny_model(8);
  const StateScorer scorer(model);
  const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {{{kAH, kB}}};
  const HmmGraph graph = build_sentence_graph(model, words);
  const RowMatrix features = random_features(9, 2);
  Emissions emissions;
  compute_emissions(scorer, graph, features, emissions);
  for (Eigen::Index t = 0; t < features.rows(); ++t)
    for (int j = 0; j < graph.node_count(); ++j)
      EXPECT_NEAR(emissions.node(t, j), model.states[graph.nodes[j].state].log_likelihood(features.row(t).transpose()),
                  1e-9);
}

TEST(LogAdd, HandlesZeroProbabilityAndLargeGaps) {
  EXPECT_EQ(log_add(kLogZero, kLogZero), kLogZero);
  EXPECT_DOUBLE_EQ(log_add(kLogZero, -3.0), -3.0);
  EXPECT_NEAR(log_add(std::log(0.25), std::log(0.5)), std::log(0.75), 1e-15);
  EXPECT_DOUBLE_EQ(log_add(-1000.0, 0.0), 0.0);
}

}  // namespace
}  // namespace lipmotion::align
