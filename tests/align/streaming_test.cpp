// The live path against the offline one: streaming MFCC statics bit for bit equal to the offline
// extractor's, deltas and accelerations equal up to rounding, the causal mean as documented;
// streaming Viterbi with an unbounded lag deciding exactly the offline Viterbi path (and, on a
// tiny graph, the best of all state paths listed by brute force); a bounded lag respected.
#include <algorithm>
#include <cmath>
#include <functional>
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include <gtest/gtest.h>

#include "align/acoustic_model.hpp"
#include "align/aligner.hpp"
#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/features.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"
#include "align/streaming_features.hpp"
#include "align/streaming_recognizer.hpp"
#include "align/tasks.hpp"
#include "audio/mfcc.hpp"
#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "support/test_support.hpp"

// Every allocation of this test program is counted, so that a test can check that the live
// path's steady state allocates nothing.
namespace {
std::atomic<long> allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace lipmotion::align {
namespace {

const std::vector<float>& clip_samples() {
  static const AudioClip clip = decode_audio(testing::sample_video("bbie9s"), 16000);
  return clip.samples;
}

// Streams `samples` in chunks of `chunk` and returns every frame released (and, into `silent`
// when given, whether each is digital silence).
RowMatrix stream_features(const std::vector<float>& samples, const MfccOptions& options, const CausalMeanOptions& mean,
                          std::size_t chunk, const Eigen::VectorXd& silence = Eigen::VectorXd::Zero(13),
                          std::vector<bool>* silent = nullptr) {
  StreamingFeatures features(options, mean, silence);
  std::vector<std::vector<double>> rows;
  std::vector<double> row(static_cast<std::size_t>(features.dimension()));
  const auto drain = [&] {
    while (features.next(row)) {
      rows.push_back(row);
      if (silent != nullptr) silent->push_back(features.released_digital_silence());
    }
  };
  for (std::size_t first = 0; first < samples.size(); first += chunk) {
    features.push({samples.data() + first, std::min(chunk, samples.size() - first)});
    drain();
    // No frame is held back longer than its lookahead needs.
    if (features.samples_pushed() >= features.samples_needed() + 10 * static_cast<std::uint64_t>(options.shift_samples()))
      ADD_FAILURE() << "frames held back";
  }
  features.end_of_input();
  drain();
  RowMatrix out(static_cast<Eigen::Index>(rows.size()), features.dimension());
  for (std::size_t t = 0; t < rows.size(); ++t) out.row(static_cast<Eigen::Index>(t)) = Eigen::Map<const Eigen::RowVectorXd>(rows[t].data(), features.dimension());
  return out;
}

TEST(StreamingFeatures, StaticsAreBitIdenticalToOfflineAndRegressionsEqual) {
  MfccOptions options = default_feature_options(false);
  options.target_kind = ParameterKind::parse("MFCC_E_D_A");  // the shipped model's kind, without _Z
  const RowMatrix offline = compute_mfcc(clip_samples(), options);
  for (const std::size_t chunk : {1ul, 37ul, 160ul, 4096ul, 1000000ul}) {
    const RowMatrix live = stream_features(clip_samples(), options, {}, chunk);
    ASSERT_EQ(live.rows(), offline.rows()) << chunk;
    ASSERT_EQ(live.cols(), 39);
    for (Eigen::Index t = 0; t < live.rows(); ++t)
      for (Eigen::Index c = 0; c < 13; ++c) ASSERT_EQ(live(t, c), offline(t, c)) << "frame " << t << " column " << c;
    EXPECT_LT((live - offline).cwiseAbs().maxCoeff(), 1e-9) << chunk;
  }
}

TEST(StreamingFeatures, DitheredStaticsAreBitIdenticalToo) {
  MfccOptions options = default_feature_options(false);
  options.target_kind = ParameterKind::parse("MFCC_0_D");
  options.add_dither = 1.0;
  const RowMatrix offline = compute_mfcc(clip_samples(), options);
  const RowMatrix live = stream_features(clip_samples(), options, {}, 333);
  ASSERT_EQ(live.rows(), offline.rows());
  EXPECT_EQ((live.leftCols(13) - offline.leftCols(13)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((live - offline).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(StreamingFeatures, CausalMeanIsTheRunningMeanWithItsPrior) {
  MfccOptions options = default_feature_options(true);
  options.target_kind = ParameterKind::parse("MFCC_E_D_A_Z");
  MfccOptions raw_options = options;
  raw_options.target_kind = ParameterKind::parse("MFCC_E_D_A");
  const RowMatrix offline = compute_mfcc(clip_samples(), options);  // the utterance's mean removed
  const RowMatrix raw = compute_mfcc(clip_samples(), raw_options);
  const Eigen::Index T = raw.rows();

  // The mean frame t loses: the frames computed when it is released (t and its lookahead of 4),
  // weighted by λ^age, and the prior counted as P frames at frame 4, forgotten alike.
  const auto expected_mean = [&](Eigen::Index t, double P, double lambda, const Eigen::RowVectorXd& prior) {
    const Eigen::Index n = std::min(t + 5, T);
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(12);
    double weight = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      sum += std::pow(lambda, static_cast<double>(n - 1 - i)) * raw.row(i).head(12);
      weight += std::pow(lambda, static_cast<double>(n - 1 - i));
    }
    const double prior_weight = P * std::pow(lambda, static_cast<double>(n - 5));
    return Eigen::RowVectorXd((sum + prior_weight * prior) / (weight + prior_weight));
  };

  // Without a prior and with (nearly) no forgetting, the last frames lose the utterance's mean,
  // as offline.
  const double long_window = 1e9;
  const RowMatrix running = stream_features(clip_samples(), options, {0.0, long_window}, 160);
  ASSERT_EQ(running.rows(), T);
  EXPECT_LT((running.rightCols(26) - offline.rightCols(26)).cwiseAbs().maxCoeff(), 1e-9);  // deltas ignore the mean
  EXPECT_LT((running.row(T - 1) - offline.row(T - 1)).cwiseAbs().maxCoeff(), 1e-5);
  for (const Eigen::Index t : {Eigen::Index{0}, Eigen::Index{50}, T - 10}) {
    const Eigen::RowVectorXd mean = expected_mean(t, 0.0, 1.0 - 1.0 / long_window, Eigen::RowVectorXd::Zero(12));
    EXPECT_LT((running.row(t).head(12) - (raw.row(t).head(12) - mean)).cwiseAbs().maxCoeff(), 1e-9) << t;
    EXPECT_EQ(running(t, 12), raw(t, 12)) << "E keeps its own value";
  }

  // With a prior: the opening frames' mean minus the model's silence mean.
  const Eigen::VectorXd silence = Eigen::VectorXd::LinSpaced(13, -1.0, 1.0);
  const double P = 50.0, window = 200.0;
  const RowMatrix primed = stream_features(clip_samples(), options, {P, window}, 160, silence);
  const Eigen::RowVectorXd prior = raw.topRows(5).leftCols(12).colwise().mean() - silence.head(12).transpose();
  for (const Eigen::Index t : {Eigen::Index{0}, Eigen::Index{100}, T - 10}) {
    const Eigen::RowVectorXd mean = expected_mean(t, P, 1.0 - 1.0 / window, prior);
    EXPECT_LT((primed.row(t).head(12) - (raw.row(t).head(12) - mean)).cwiseAbs().maxCoeff(), 1e-9) << t;
  }
}

// 1 s of zeros, the clip, 0.5 s of zeros, the clip's first second: digital silence before any
// sound and between sounds.
std::vector<float> clip_with_zeros() {
  std::vector<float> samples(16000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  samples.insert(samples.end(), 8000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().begin() + 16000);
  return samples;
}

TEST(StreamingFeatures, DigitalSilenceStaysOutOfTheMeanAndTheRegressions) {
  MfccOptions options = default_feature_options(true);
  options.target_kind = ParameterKind::parse("MFCC_E_D_A_Z");
  MfccOptions raw_options = options;
  raw_options.target_kind = ParameterKind::parse("MFCC_E_D_A");
  const std::vector<float> samples = clip_with_zeros();
  // Offline: the statics, and the regressions within the runs of digital silence and sound.
  const RowMatrix raw = compute_mfcc(samples, raw_options);
  const std::vector<bool> offline_silent = MfccExtractor(raw_options).digital_silence(samples);
  const Eigen::Index T = raw.rows();
  const std::size_t inner_zeros = (16000 + clip_samples().size() + 4000) / 160;
  ASSERT_TRUE(offline_silent[50] && !offline_silent[150] && offline_silent[inner_zeros] && !offline_silent[T - 10]);

  const double long_window = 1e9;
  std::vector<bool> silent;
  const RowMatrix live = stream_features(samples, options, {0.0, long_window}, 160, Eigen::VectorXd::Zero(13), &silent);
  ASSERT_EQ(live.rows(), T);
  EXPECT_EQ(silent, offline_silent);
  // The deltas and accelerations are offline's, within runs: no -1e10 reaches the sound frames.
  EXPECT_LT((live.rightCols(26) - raw.rightCols(26)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(live.col(12), raw.col(12)) << "E keeps its own value, LZERO in digital silence";
  for (Eigen::Index t = 0; t < T; ++t)
    if (!silent[static_cast<std::size_t>(t)]) {
      ASSERT_LT(live.row(t).cwiseAbs().maxCoeff(), 1e3) << t;
    }

  // The causal mean of frame t: the mean of the frames with sound among those computed when it is
  // released (t and its lookahead of 4), the zeros neither counted nor forgetting anything.
  const double lambda = 1.0 - 1.0 / long_window;
  const auto sound_mean = [&](Eigen::Index t) {
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(12);
    double weight = 0.0, age = 0.0;  // age: frames with sound after frame i
    for (Eigen::Index i = std::min(t + 5, T) - 1; i >= 0; --i) {
      if (silent[static_cast<std::size_t>(i)]) continue;
      sum += std::pow(lambda, age) * raw.row(i).head(12);
      weight += std::pow(lambda, age);
      age += 1.0;
    }
    return Eigen::RowVectorXd(sum / weight);
  };
  const auto first_sound = static_cast<Eigen::Index>(std::find(silent.begin(), silent.end(), false) - silent.begin());
  for (const Eigen::Index t : {first_sound, first_sound + 100, T - 10})
    EXPECT_LT((live.row(t).head(12) - (raw.row(t).head(12) - sound_mean(t))).cwiseAbs().maxCoeff(), 1e-9) << t;

  // The prior is seeded from the first frames with sound whose windows the zeros do not reach
  // (two frames after the last frame of zeros, whose windows overlap it), not from the zeros.
  const Eigen::Index first_clean = first_sound + 2;
  const Eigen::VectorXd model_silence = Eigen::VectorXd::LinSpaced(13, -1.0, 1.0);
  const double P = 50.0;
  std::vector<bool> near;
  StreamingFeatures streamed(options, {P, long_window}, model_silence);
  std::vector<double> row(static_cast<std::size_t>(streamed.dimension()));
  RowMatrix primed(T, streamed.dimension());
  streamed.push(samples);
  streamed.end_of_input();
  for (Eigen::Index t = 0; streamed.next(row); ++t) {
    primed.row(t) = Eigen::Map<const Eigen::RowVectorXd>(row.data(), streamed.dimension());
    near.push_back(streamed.released_near_digital_silence());
  }
  ASSERT_EQ(near.size(), silent.size());
  // All samples pushed before the end and read after it: the same deltas as read on the way.
  EXPECT_LT((primed.rightCols(26) - raw.rightCols(26)).cwiseAbs().maxCoeff(), 1e-6);
  const auto zeros_start = static_cast<std::size_t>(std::find(silent.begin() + first_sound, silent.end(), true) - silent.begin());
  EXPECT_TRUE(near[static_cast<std::size_t>(first_sound)] && near[static_cast<std::size_t>(first_sound + 1)]);
  EXPECT_FALSE(near[static_cast<std::size_t>(first_clean)]);
  EXPECT_TRUE(near[zeros_start - 1] && near[zeros_start - 2] && !near[zeros_start - 3]) << "cut by the zeros after it";
  const Eigen::RowVectorXd prior =
      raw.middleRows(first_clean, 5).leftCols(12).colwise().mean() - model_silence.head(12).transpose();
  const double sound_before = static_cast<double>(first_clean + 5 - first_sound);  // the frames with sound so far
  const Eigen::RowVectorXd expected = (P * prior + sound_mean(first_clean) * sound_before) / (P + sound_before);
  EXPECT_LT((primed.row(first_clean).head(12) - (raw.row(first_clean).head(12) - expected)).cwiseAbs().maxCoeff(), 1e-6);

  // Audio without digital silence is computed as before: the clip's own frames, after the
  // zeros, are those of the clip alone, once the edge of the zeros is out of reach.
  MfccOptions plain = raw_options;
  const RowMatrix alone = stream_features(clip_samples(), plain, {}, 160);
  const RowMatrix after_zeros = stream_features(samples, plain, {}, 160);
  for (Eigen::Index t = 10; t < alone.rows() - 10; ++t)
    ASSERT_EQ(after_zeros.row(100 + t), alone.row(t)) << t;
}

TEST(StreamingFeatures, ShortAndEmptyInputReleaseWhatOfflineWould) {
  const MfccOptions options = default_feature_options(true);
  for (const std::size_t samples : {0ul, 399ul, 400ul, 401ul, 560ul, 1200ul}) {
    const std::vector<float> head(clip_samples().begin(), clip_samples().begin() + static_cast<std::ptrdiff_t>(samples));
    const RowMatrix live = stream_features(head, options, {}, 100);
    EXPECT_EQ(live.rows(), MfccExtractor(options).frame_count(samples)) << samples;
  }
}

TEST(StreamingFeatures, RefusesFeaturesThatNeedTheWholeUtterance) {
  MfccOptions options = default_feature_options(true);
  options.normalise_energy = true;
  options.target_kind = ParameterKind::parse("MFCC_E_D_A_Z");
  EXPECT_THROW(StreamingFeatures(options, {}, Eigen::VectorXd::Zero(13)), UsageError);
  EXPECT_THROW((CausalMeanOptions{-1.0, 100.0}.validate()), UsageError);
  EXPECT_THROW((CausalMeanOptions{10.0, 0.5}.validate()), UsageError);
}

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
    const std::vector<int> phones = {kSilence, 2, 6};
    for (int p : phones) {
      model.phone_bigram(kSentenceBoundary, p) = std::log(uniform(rng));
      model.phone_bigram(p, kSentenceBoundary) = std::log(uniform(rng));
      for (int q : phones) model.phone_bigram(p, q) = std::log(uniform(rng));
    }
    graph = build_phone_loop(model);
  }
};

// The best state path by listing every one: log-probability of initial arc, arcs, final arc and
// emissions (the best arc when junctions give several between two nodes).
double brute_force_best(const HmmGraph& graph, const RowMatrix& e, std::vector<int>& best_path) {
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
      const double total = so_far + final_[path.back()];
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
    std::vector<PhoneId> live_phones;
    for (const DecodedSegment& s : live) live_phones.insert(live_phones.end(), static_cast<std::size_t>(s.end_frame - s.first_frame), s.segment.phone);
    for (std::size_t t = 0; t < best_path.size(); ++t)
      EXPECT_EQ(live_phones[t], loop.graph.segments[loop.graph.nodes[best_path[t]].segment].phone) << seed << " frame " << t;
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
    model = AcousticModel::prototype(Eigen::VectorXd::Zero(D), Eigen::VectorXd::Ones(D), Eigen::VectorXd::Constant(D, 0.01));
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

TEST(StreamingRecognizer, AllocatesNothingPerFrameOnceRunning) {
  const LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  StreamingRecognizer recognizer(shipped.model, shipped.features, {});
  // The clip, 0.5 s of digital silence, the clip again.
  std::vector<float> samples = clip_samples();
  samples.insert(samples.end(), 8000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  std::vector<LivePhone> phones;
  phones.reserve(256);
  std::size_t at = 0;
  const auto feed = [&](std::size_t until) {
    for (; at + 160 <= until; at += 160) recognizer.push({samples.data() + at, 160}, phones);
  };
  feed(16000);  // 1 s: every buffer at its working size
  const long before = allocations.load();
  feed(samples.size());
  EXPECT_EQ(allocations.load() - before, 0) << "allocations while recognising " << (samples.size() - 16000) / 16000.0 << " s";
  EXPECT_GT(phones.size(), 10u);
  recognizer.finish(phones);
  EXPECT_EQ(phones.back().phone.phone, kSilence);
}

TEST(StreamingRecognizer, WithoutTheCausalMeanAndLagItIsOfflineRecognition) {
  // The shipped model's features without _Z: then the live features are the offline ones (up to
  // rounding in the deltas), and with an unbounded lag every phone and time must be offline
  // recognition's.
  LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  MfccOptions features = shipped.features;
  features.target_kind = ParameterKind::parse("MFCC_E_D_A");
  StreamingRecognizerOptions options;
  options.max_lag_frames = 30000;
  for (const std::string id : {"bbie9s", "lbbk6p"}) {
    const AudioClip clip = decode_audio(testing::sample_video(id), 16000);
    StreamingRecognizer recognizer(shipped.model, features, options);
    std::vector<LivePhone> live;
    for (std::size_t at = 0; at < clip.samples.size(); at += 160)
      recognizer.push({clip.samples.data() + at, std::min<std::size_t>(160, clip.samples.size() - at)}, live);
    recognizer.finish(live);
    const Utterance utterance{compute_mfcc(clip, features), features.target_rate * 1e-7, clip.duration(), {}};
    const Alignment offline = Aligner(shipped.model).recognize(utterance);
    ASSERT_EQ(live.size(), offline.phones.size()) << id;
    for (std::size_t i = 0; i < live.size(); ++i) {
      EXPECT_EQ(live[i].phone.phone, offline.phones[i].phone) << id << " " << i;
      EXPECT_NEAR(live[i].phone.start, offline.phones[i].start, 1e-9) << id << " " << i;
      EXPECT_NEAR(live[i].phone.end, offline.phones[i].end, 1e-9) << id << " " << i;
      EXPECT_LE(live[i].decided_at, clip.duration() + 1e-9);
    }
    // Most phones were decided while the audio was still coming.
    EXPECT_GT(std::count_if(live.begin(), live.end(), [](const LivePhone& p) { return !p.at_end; }), 10) << id;
  }
}

TEST(StreamingRecognizer, APauseIsWrittenInPiecesAsItIsDecided) {
  // The clip, 3 s of its own opening background, the clip again.
  const LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  std::vector<float> samples = clip_samples();
  for (int k = 0; k < 12; ++k) samples.insert(samples.end(), clip_samples().begin(), clip_samples().begin() + 4000);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  StreamingRecognizerOptions options;
  options.max_lag_frames = 20;
  StreamingRecognizer recognizer(shipped.model, shipped.features, options);
  std::vector<LivePhone> phones;
  for (std::size_t at = 0; at < samples.size(); at += 160)
    recognizer.push({samples.data() + at, std::min<std::size_t>(160, samples.size() - at)}, phones);
  recognizer.finish(phones);
  const double pause_start = static_cast<double>(clip_samples().size()) / 16000, pause_end = pause_start + 3.0;
  int pieces = 0;
  for (std::size_t i = 0; i < phones.size(); ++i) {
    const PhoneInterval& p = phones[i].phone;
    if (i > 0) {
      EXPECT_NEAR(p.start, phones[i - 1].phone.end, 1e-9);
    }
    if (p.phone != kSilence || p.end < pause_start + 0.3 || p.end > pause_end - 0.3) continue;
    ++pieces;
    // Written within the lag (and the features' 65 ms) of its end, each piece at least the lag.
    EXPECT_LE(phones[i].decided_at - p.end, 0.2 + 0.065 + 1e-9) << p.start << " " << p.end;
    EXPECT_GE(p.end - p.start, 0.2 - 1e-9) << p.start << " " << p.end;
  }
  EXPECT_GE(pieces, 8) << "the pause is written as it goes, not after it";
}

const LoadedModel& shipped_model() {
  static const LoadedModel model = load_model(testing::shipped_model_file("aligner.hmm"));
  return model;
}

// Streams `samples` 10 ms at a time through `recognizer` to the end.
std::vector<LivePhone> recognise(StreamingRecognizer& recognizer, const std::vector<float>& samples) {
  std::vector<LivePhone> phones;
  for (std::size_t at = 0; at < samples.size(); at += 160)
    recognizer.push({samples.data() + at, std::min<std::size_t>(160, samples.size() - at)}, phones);
  recognizer.finish(phones);
  for (std::size_t i = 1; i < phones.size(); ++i) EXPECT_NEAR(phones[i].phone.start, phones[i - 1].phone.end, 1e-9) << i;
  return phones;
}
std::vector<LivePhone> recognise(const std::vector<float>& samples, const StreamingRecognizerOptions& options = {}) {
  StreamingRecognizer recognizer(shipped_model().model, shipped_model().features, options);
  return recognise(recognizer, samples);
}

std::vector<PhoneId> speech_phones(const std::vector<LivePhone>& phones) {
  std::vector<PhoneId> out;
  for (const LivePhone& p : phones)
    if (p.phone.phone != kSilence) out.push_back(p.phone.phone);
  return out;
}

// `samples` with `count` zeros inserted at sample `at`.
std::vector<float> with_zeros(std::vector<float> samples, std::size_t at, std::size_t count) {
  samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(at), count, 0.0f);
  return samples;
}

TEST(StreamingRecognizer, DigitalSilenceBeforeInsideOrAfterTheClipChangesNoPhone) {
  // bbie9s's speech starts at 0.34 s: zeros 1 s before it, 0.5 s into its opening silence at
  // 0.2 s, 1 s after it. Before the fix the zeros' log energy (-1e10) wrecked all three.
  const std::vector<PhoneId> plain = speech_phones(recognise(clip_samples()));
  ASSERT_GT(plain.size(), 10u);
  const std::vector<LivePhone> before = recognise(with_zeros(clip_samples(), 0, 16000));
  EXPECT_EQ(speech_phones(before), plain);
  for (const LivePhone& p : before)
    if (p.phone.start < 1.0) {
      EXPECT_EQ(p.phone.phone, kSilence) << p.phone.start << " " << p.phone.end;
    }
  EXPECT_EQ(speech_phones(recognise(with_zeros(clip_samples(), 3200, 8000))), plain);
  const std::vector<LivePhone> after = recognise(with_zeros(clip_samples(), clip_samples().size(), 16000));
  EXPECT_EQ(speech_phones(after), plain);
  EXPECT_NEAR(after.back().phone.end, static_cast<double>(clip_samples().size() + 16000) / 16000, 1e-9);
}

TEST(StreamingRecognizer, AMutedMicrophoneIsSilenceWrittenAsItGoes) {
  // 1 s of zeros in the middle of "nine" (at 1.5 s): after digital_gap_frames of them, silence.
  StreamingRecognizerOptions options;
  const std::vector<float> muted = with_zeros(clip_samples(), 24000, 16000);
  const double mute_start = 1.5, mute_end = 2.5;
  const std::vector<LivePhone> phones = recognise(muted, options);
  int pieces = 0;
  for (const LivePhone& p : phones) {
    // (The frames whose 25 ms window reaches the sound after the zeros have sound.)
    if (p.phone.end <= mute_start + options.digital_gap_frames * 0.01 + 0.03 || p.phone.start >= mute_end - 0.025) continue;
    EXPECT_EQ(p.phone.phone, kSilence) << p.phone.start << " " << p.phone.end;
    // Written while the zeros came in, within the lag (and the features' 65 ms) of its end.
    if (p.phone.end < mute_end - 0.1) {
      ++pieces;
      EXPECT_LE(p.decided_at - p.phone.end, options.max_lag_frames * 0.01 + 0.065 + 1e-9) << p.phone.start;
    }
  }
  EXPECT_GE(pieces, 3);
  // Taken for a gap inside speech throughout, the zeros would keep the phone before them going.
  options.digital_gap_frames = 30000;
  const std::vector<LivePhone> held = recognise(muted, options);
  EXPECT_TRUE(std::any_of(held.begin(), held.end(), [](const LivePhone& p) {
    return p.phone.phone != kSilence && p.phone.end - p.phone.start > 0.8;
  }));
}

// A 3 s frequency sweep, 100 Hz rising: no speech of anyone's, which recognize refuses.
std::vector<float> sweep() {
  std::vector<float> samples(48000);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t = static_cast<double>(i) / 16000;
    samples[i] = static_cast<float>(std::round(8000.0 * std::sin(2.0 * M_PI * (100.0 * t + 1000.0 * t * t))));
  }
  return samples;
}

TEST(StreamingRecognizer, TheScoreCheckWritesSilenceForWhatTheSpeakerNeverSaid) {
  // The sweep, then the clip: refused while the sweep fills the window, phones again once the
  // clip's speech does.
  std::vector<float> samples = sweep();
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  StreamingRecognizerOptions options;
  StreamingRecognizer checked(shipped_model().model, shipped_model().features, options);
  ASSERT_TRUE(checked.score_check_enabled());
  const std::vector<LivePhone> phones = recognise(checked, samples);
  // Judged once an eighth of the window (25 frames with sound) is decided, and the lag.
  const double judged = options.score_check.window_frames / 8 * 0.01 + options.max_lag_frames * 0.01;
  for (const LivePhone& p : phones)
    if (p.phone.start >= judged && p.phone.start < 3.0) {
      EXPECT_EQ(p.phone.phone, kSilence) << p.phone.start;
    }
  EXPECT_GT(std::count_if(phones.begin(), phones.end(), [](const LivePhone& p) { return p.refused; }), 3);
  EXPECT_LT(checked.lowest_margin(), -10.0);
  EXPECT_TRUE(std::any_of(phones.begin(), phones.end(), [](const LivePhone& p) {
    return p.phone.phone != kSilence && p.phone.start > 3.0 + 1.5;
  })) << "resumes when the speech fills the window";
  EXPECT_FALSE(checked.refusing());

  // Without the check, the sweep is phones.
  options.score_check.enabled = false;
  const std::vector<LivePhone> unchecked = recognise(samples, options);
  EXPECT_GT(std::count_if(unchecked.begin(), unchecked.end(), [&](const LivePhone& p) {
              return p.phone.phone != kSilence && p.phone.start >= judged && p.phone.start < 3.0;
            }),
            2);
  EXPECT_FALSE(std::any_of(unchecked.begin(), unchecked.end(), [](const LivePhone& p) { return p.refused; }));
}

TEST(StreamingRecognizer, TheScoreCheckLeavesTheSpeakersSpeechAlone) {
  for (const std::string id : {"bbie9s", "lbbk6p", "srab1s"}) {
    const AudioClip clip = decode_audio(testing::sample_video(id), 16000);
    StreamingRecognizer checked(shipped_model().model, shipped_model().features, {});
    const std::vector<LivePhone> phones = recognise(checked, clip.samples);
    EXPECT_GT(checked.lowest_margin(), 2.0) << id;
    StreamingRecognizerOptions off;
    off.score_check.enabled = false;
    const std::vector<LivePhone> unchecked = recognise(clip.samples, off);
    ASSERT_EQ(phones.size(), unchecked.size()) << id;
    for (std::size_t i = 0; i < phones.size(); ++i) {
      EXPECT_FALSE(phones[i].refused);
      EXPECT_EQ(phones[i].phone.phone, unchecked[i].phone.phone);
      EXPECT_EQ(phones[i].phone.end, unchecked[i].phone.end);
    }
  }
  // A model without training scores has nothing to judge against: no check.
  AcousticModel unscored = shipped_model().model;
  unscored.scores = ScoreStatistics{};
  EXPECT_FALSE(StreamingRecognizer(unscored, shipped_model().features, {}).score_check_enabled());
}

TEST(StreamingRecognizer, RejectsAbsurdOptions) {
  StreamingRecognizerOptions options;
  options.max_lag_frames = 0;
  EXPECT_THROW(options.validate(), UsageError);
  options.max_lag_frames = 1000000;
  EXPECT_THROW(options.validate(), UsageError);
  options.max_lag_frames = 20;
  EXPECT_NO_THROW(options.validate());
  for (const int frames : {-1, 30001}) {
    StreamingRecognizerOptions gap;
    gap.digital_gap_frames = frames;
    EXPECT_THROW(gap.validate(), UsageError) << frames;
  }
  for (const int frames : {0, -5, 30001}) {
    StreamingRecognizerOptions window;
    window.score_check.window_frames = frames;
    EXPECT_THROW(window.validate(), UsageError) << frames;
  }
  for (const double deviations : {0.0, -1.0, std::nan(""), 1e7}) {
    StreamingRecognizerOptions check;
    check.score_check.max_score_deviations = deviations;
    EXPECT_THROW(check.validate(), UsageError) << deviations;
  }
}

}  // namespace
}  // namespace lipmotion::align
