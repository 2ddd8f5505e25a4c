#include "align/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/features.hpp"
#include "align/hmm_algorithms.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"

namespace lipmotion::align {
namespace {

// Utterances per accumulator: a fixed partition, so that sums are added in the same order
// whatever the number of threads.
constexpr std::size_t kUtterancesPerChunk = 8;
// Frame posteriors below this are left out of the statistics (HTK prunes likewise).
constexpr double kMinPosterior = 1e-7;

struct StateAccumulator {
  Eigen::VectorXd occupancy;  // per component
  RowMatrix moments;          // components x 2D: sums of x, then of x*x
};

struct Accumulators {
  std::vector<StateAccumulator> states;
  std::vector<Eigen::MatrixXd> transitions;  // per HMM (AcousticModel::hmm)
  PassStatistics pass;

  explicit Accumulators(const AcousticModel& model) {
    states.resize(model.states.size());
    for (std::size_t s = 0; s < model.states.size(); ++s) {
      states[s].occupancy = Eigen::VectorXd::Zero(model.states[s].components());
      states[s].moments = RowMatrix::Zero(model.states[s].components(), 2 * model.dim());
    }
    for (int h = 0; h < model.hmm_count(); ++h)
      transitions.push_back(Eigen::MatrixXd::Zero(model.hmm(h).transitions.rows(), model.hmm(h).transitions.cols()));
  }
  void add(const Accumulators& other) {
    for (std::size_t s = 0; s < states.size(); ++s) {
      states[s].occupancy += other.states[s].occupancy;
      states[s].moments += other.states[s].moments;
    }
    for (std::size_t h = 0; h < transitions.size(); ++h) transitions[h] += other.transitions[h];
    pass.log_likelihood += other.pass.log_likelihood;
    pass.frames += other.pass.frames;
    pass.utterances += other.pass.utterances;
  }
};

// Per-thread scratch space, grown to the longest utterance and then reused.
struct Workspace {
  Emissions emissions;
  Emissions confined;  // one column per graph node, for reference times
  ForwardBackwardWorkspace fb;
  RowMatrix state_posterior;
  RowMatrix lifted;
  RowMatrix responsibilities;
};

void add_transition_counts(const HmmGraph& graph, const GraphArc& arc, double count, Accumulators& acc) {
  for (const TransitionRef& tr : graph.transitions_of(arc)) acc.transitions[tr.hmm](tr.from, tr.to) += count;
}

// The emissions with one column per node of `graph`, impossible (log 0) where the reference
// times forbid the node: a word's states outside its span widened by `tolerance`, a silence's
// inside some word's span narrowed by as much.
void confine_to_reference(const HmmGraph& graph, const Emissions& em, std::span<const WordFrames> words, int tolerance,
                          Emissions& out) {
  const Eigen::Index T = em.frames();
  const int N = graph.node_count();
  out.state_log_likelihood.resize(T, N);
  out.column_of_node.resize(static_cast<std::size_t>(N));
  std::vector<bool> within_word(static_cast<std::size_t>(T), false);
  for (const WordFrames& w : words)
    for (Eigen::Index t = std::max<Eigen::Index>(0, w.first + tolerance);
         t < std::min<Eigen::Index>(T, w.end - tolerance); ++t)
      within_word[static_cast<std::size_t>(t)] = true;
  for (int j = 0; j < N; ++j) {
    out.column_of_node[static_cast<std::size_t>(j)] = j;
    const int word = graph.segments[static_cast<std::size_t>(graph.nodes[static_cast<std::size_t>(j)].segment)].word;
    for (Eigen::Index t = 0; t < T; ++t) {
      const bool allowed = word < 0 ? !within_word[static_cast<std::size_t>(t)]
                                    : t >= words[static_cast<std::size_t>(word)].first - tolerance &&
                                          t < words[static_cast<std::size_t>(word)].end + tolerance;
      out.state_log_likelihood(t, j) = allowed ? em.node(t, j) : kLogZero;
    }
  }
}

// E-step for one utterance: state, component and transition posteriors into `acc`.
bool accumulate(const AcousticModel& model, const StateScorer& scorer, const TrainingUtterance& utterance,
                const TrainingOptions& options, Workspace& ws, Accumulators& acc) {
  const HmmGraph graph = build_sentence_graph(model, utterance.words, options.graph);
  const RowMatrix& x = utterance.features;
  const Eigen::Index T = x.rows();
  if (graph.minimum_frames() > T || T == 0) return false;
  Emissions& em = ws.emissions;
  compute_emissions(scorer, graph, x, em, utterance.digital_silence, model.hmms[phonetics::kSilence].states);
  // The paths the reference times allow, or all of them when none fits the references' spans.
  const Emissions* path_emissions = &em;
  double log_total = kLogZero;
  if (options.reference_times.enabled && utterance.word_frames.size() == utterance.words.size()) {
    confine_to_reference(graph, em, utterance.word_frames, options.reference_times.tolerance_frames, ws.confined);
    log_total = forward(graph, ws.confined, ws.fb.alpha);
    if (std::isfinite(log_total)) path_emissions = &ws.confined;
  }
  if (path_emissions == &em) log_total = forward(graph, em, ws.fb.alpha);
  if (!std::isfinite(log_total)) return false;
  backward(graph, *path_emissions, ws.fb.beta);
  const RowMatrix& alpha = ws.fb.alpha;
  const RowMatrix& beta = ws.fb.beta;

  // Transitions: each arc's expected number of uses.
  for (const GraphArc& arc : graph.initial_arcs)
    add_transition_counts(graph, arc,
                          std::exp(arc.log_prob + path_emissions->node(0, arc.to) + beta(0, arc.to) - log_total), acc);
  for (const GraphArc& arc : graph.final_arcs)
    add_transition_counts(graph, arc, std::exp(alpha(T - 1, arc.from) + arc.log_prob - log_total), acc);
  for (const GraphArc& arc : graph.arcs) {
    double count = 0.0;
    for (Eigen::Index t = 0; t + 1 < T; ++t) {
      const double log_xi =
          alpha(t, arc.from) + arc.log_prob + path_emissions->node(t + 1, arc.to) + beta(t + 1, arc.to) - log_total;
      if (log_xi > -30.0) count += std::exp(log_xi);
    }
    if (count > 0.0) add_transition_counts(graph, arc, count, acc);
  }

  // State occupancies (nodes sharing a state, as sp and SIL's middle state do, add up).
  const auto S = static_cast<Eigen::Index>(em.used_states.size());
  ws.state_posterior.setZero(T, S);
  for (Eigen::Index t = 0; t < T; ++t)
    for (int j = 0; j < graph.node_count(); ++j) {
      const double gamma = std::exp(alpha(t, j) + beta(t, j) - log_total);
      if (gamma > kMinPosterior) ws.state_posterior(t, em.column_of_node[j]) += gamma;
    }
  const Eigen::Index D = x.cols();
  ws.lifted.resize(T, 2 * D);
  ws.lifted.leftCols(D) = x;
  ws.lifted.rightCols(D) = x.array().square();
  for (Eigen::Index c = 0; c < S; ++c) {
    const int first = em.component_offsets[c];
    const int K = em.component_offsets[c + 1] - first;
    // Component responsibilities: state posterior x component share of the state's likelihood.
    ws.responsibilities = (em.component_log_likelihood.middleCols(first, K).colwise() - em.state_log_likelihood.col(c))
                              .array()
                              .exp()
                              .colwise() *
                          ws.state_posterior.col(c).array();
    // Digital silence is no observation: it teaches the Gaussians nothing (and the -inf
    // log-likelihoods of the speech states before and after the sound would make the shares NaN).
    for (std::size_t t = 0; t < em.digital_silence.size(); ++t)
      if (em.digital_silence[t]) ws.responsibilities.row(static_cast<Eigen::Index>(t)).setZero();
    StateAccumulator& sa = acc.states[em.used_states[c]];
    sa.occupancy += ws.responsibilities.colwise().sum().transpose();
    sa.moments.noalias() += ws.responsibilities.transpose() * ws.lifted;
  }
  acc.pass.log_likelihood += log_total;
  acc.pass.frames += static_cast<std::size_t>(em.sound_frames);
  acc.pass.utterances += 1;
  return true;
}

// A state's Gaussians mixed with its prior's (MapAdaptationOptions): `sa`'s sums count in full,
// the prior's parameters as `prior_weight` frames of data.
void map_update(DiagonalGmm& g, const DiagonalGmm& prior, const StateAccumulator& sa, const MapAdaptationOptions& map,
                const Eigen::VectorXd& variance_floor) {
  const Eigen::Index D = g.dim();
  const double tau = map.prior_weight;
  const double total = sa.occupancy.sum();
  for (Eigen::Index k = 0; k < g.components(); ++k) {
    const double n = sa.occupancy[k];
    g.means.row(k) = (tau * prior.means.row(k) + sa.moments.row(k).head(D)) / (tau + n);
    if (map.variances) {
      const Eigen::RowVectorXd prior_second =
          prior.variances.row(k) + prior.means.row(k).cwiseProduct(prior.means.row(k));
      g.variances.row(k) =
          ((tau * prior_second + sa.moments.row(k).tail(D)) / (tau + n) - g.means.row(k).cwiseProduct(g.means.row(k)))
              .cwiseMax(variance_floor.transpose());
    }
    if (map.weights) g.weights[k] = (tau * prior.weights[k] + n) / (tau + total);
  }
}

// The blocks of a block-diagonal transform are of equal size.
void check_mllr_blocks(const MapAdaptationOptions& options, Eigen::Index dim) {
  if (dim % options.mllr_blocks != 0)
    throw UsageError(fmt::format("MLLR blocks ({}) must divide the feature dimension ({})", options.mllr_blocks, dim));
}

// MLLR (MapAdaptationOptions): per state of `prior`, its regression class (0: speech, 1: silence).
std::vector<int> regression_classes(const AcousticModel& prior, bool silence_class) {
  std::vector<int> class_of(prior.states.size(), 0);
  if (silence_class)
    for (int h : {static_cast<int>(phonetics::kSilence), kShortPauseHmm})
      for (int s : prior.hmms[static_cast<std::size_t>(h)].states) class_of[static_cast<std::size_t>(s)] = 1;
  return class_of;
}

// Relative weight of the ridge towards the identity, against G's mean diagonal element.
constexpr double kMllrRidge = 1e-6;

// One row of a class's transform: w solving (G + lambda I) w = k + lambda w_identity over the
// columns of the row's block (the bias first), from the Gaussians of the states in `states`.
Eigen::VectorXd mllr_row(const AcousticModel& prior, const Accumulators& acc, std::span<const std::size_t> states,
                         Eigen::Index row, Eigen::Index block_first, Eigen::Index block_size) {
  const Eigen::Index n = block_size + 1;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd k = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd xi(n);
  xi[0] = 1.0;
  for (std::size_t s : states) {
    const DiagonalGmm& g = prior.states[s];
    const StateAccumulator& sa = acc.states[s];
    for (Eigen::Index m = 0; m < g.components(); ++m) {
      if (!(sa.occupancy[m] > 0.0)) continue;
      xi.tail(block_size) = g.means.row(m).segment(block_first, block_size).transpose();
      const double precision = 1.0 / g.variances(m, row);
      G.selfadjointView<Eigen::Lower>().rankUpdate(xi, sa.occupancy[m] * precision);
      k += (sa.moments(m, row) * precision) * xi;
    }
  }
  G = G.selfadjointView<Eigen::Lower>();
  Eigen::VectorXd identity = Eigen::VectorXd::Zero(n);
  identity[1 + row - block_first] = 1.0;
  const double lambda = kMllrRidge * G.trace() / static_cast<double>(n) + std::numeric_limits<double>::min();
  G.diagonal().array() += lambda;
  return G.ldlt().solve(k + lambda * identity);
}

// Each regression class's transform W (D x (1 + D), mu' = W [1; mu]) of `prior`'s means from the
// statistics `acc`; the identity for a class with too little data.
std::vector<Eigen::MatrixXd> estimate_mllr(const AcousticModel& prior, const Accumulators& acc,
                                           const MapAdaptationOptions& options) {
  const Eigen::Index D = prior.dim();
  check_mllr_blocks(options, D);
  const Eigen::Index block_size = D / options.mllr_blocks;
  const std::vector<int> class_of = regression_classes(prior, options.mllr_silence_class);
  const int classes = options.mllr_silence_class ? 2 : 1;
  std::vector<Eigen::MatrixXd> transforms;
  for (int c = 0; c < classes; ++c) {
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(D, D + 1);
    W.rightCols(D).setIdentity();
    std::vector<std::size_t> states;
    double occupancy = 0.0;
    for (std::size_t s = 0; s < prior.states.size(); ++s)
      if (class_of[s] == c) {
        states.push_back(s);
        occupancy += acc.states[s].occupancy.sum();
      }
    // As many frames as the transform has parameters: fewer would fit the few Gaussians they saw.
    if (occupancy >= static_cast<double>(D * (block_size + 1))) {
      for (Eigen::Index i = 0; i < D; ++i) {
        const Eigen::Index first = i / block_size * block_size;
        const Eigen::VectorXd w = mllr_row(prior, acc, states, i, first, block_size);
        W(i, 0) = w[0];
        W.row(i).segment(1 + first, block_size) = w.tail(block_size).transpose();
      }
    }
    transforms.push_back(std::move(W));
  }
  return transforms;
}

// The M-step: maximum likelihood, or MAP against `prior` (when given) for its states.
void maximise(AcousticModel& model, const Accumulators& acc, const TrainingOptions& options, ReestimationScope scope,
              const AcousticModel* prior = nullptr) {
  const Eigen::Index D = model.dim();
  std::vector<bool> learns(model.states.size(), true);
  std::vector<bool> hmm_learns(static_cast<std::size_t>(model.hmm_count()), true);
  if (scope == ReestimationScope::word_hmms_and_silence) {
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
      if (p == phonetics::kSilence) continue;
      hmm_learns[p] = false;
      for (int s : model.hmms[p].states) learns[static_cast<std::size_t>(s)] = false;
    }
  }
  for (std::size_t s = 0; s < model.states.size(); ++s) {
    if (!learns[s]) continue;
    const StateAccumulator& sa = acc.states[s];
    DiagonalGmm& g = model.states[s];
    if (prior != nullptr && s < prior->states.size()) {
      map_update(g, prior->states[s], sa, options.adaptation, model.variance_floor);
      continue;
    }
    const double total = sa.occupancy.sum();
    if (total < options.min_state_occupancy) continue;  // too little data: keep what it has
    for (Eigen::Index k = 0; k < g.components(); ++k) {
      const double n = sa.occupancy[k];
      // A component with almost no data keeps its Gaussian and a tiny weight.
      if (n < 1.0) {
        g.weights[k] = std::max(n, 1e-3) / total;
        continue;
      }
      g.weights[k] = n / total;
      g.means.row(k) = sa.moments.row(k).head(D) / n;
      g.variances.row(k) = (sa.moments.row(k).tail(D) / n - g.means.row(k).array().square().matrix())
                               .cwiseMax(model.variance_floor.transpose());
    }
    g.weights /= g.weights.sum();
  }
  // Under MAP, the prior's HMMs keep their transitions unless asked (MapAdaptationOptions).
  const int kept_transitions = prior != nullptr && !options.adaptation.transitions ? prior->hmm_count() : 0;
  for (int h = kept_transitions; h < model.hmm_count(); ++h) {
    if (!hmm_learns[static_cast<std::size_t>(h)]) continue;
    PhoneHmm& hmm = model.hmm(h);
    for (Eigen::Index r = 0; r <= hmm.emitting(); ++r) {
      const double total = acc.transitions[h].row(r).sum();
      if (total < options.min_state_occupancy) continue;
      for (Eigen::Index c = 0; c < hmm.transitions.cols(); ++c)
        if (hmm.transitions(r, c) > 0.0)
          hmm.transitions(r, c) = std::max(acc.transitions[h](r, c) / total, options.min_transition_probability);
      hmm.transitions.row(r) /= hmm.transitions.row(r).sum();
    }
  }
}

// Global mean and variance of every frame with sound, summed in utterance order.
std::pair<Eigen::VectorXd, Eigen::VectorXd> global_moments(std::span<const TrainingUtterance> utterances) {
  const Eigen::Index D = utterances.front().features.cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(D), sum_sq = Eigen::VectorXd::Zero(D);
  double n = 0.0;
  for (const TrainingUtterance& u : utterances) {
    if (u.features.cols() != D) throw Error("utterance " + u.id + " has features of another dimension");
    const RowMatrix x = u.sound_features();
    sum += x.colwise().sum().transpose();
    sum_sq += x.array().square().colwise().sum().matrix().transpose();
    n += static_cast<double>(x.rows());
  }
  if (n < 2.0) throw Error("the training utterances hold no frames");
  const Eigen::VectorXd mean = sum / n;
  return {mean, (sum_sq / n - mean.cwiseProduct(mean)).cwiseMax(1e-12)};
}

// Each utterance's best alignment to its transcript (not found when it cannot fit).
std::vector<Decoding> decode_utterances(const AcousticModel& model, const StateScorer& scorer,
                                        std::span<const TrainingUtterance> utterances, const TrainingOptions& options) {
  std::vector<Decoding> decodings(utterances.size());
  parallel_for(
      utterances.size(),
      [&](std::size_t i) {
        const HmmGraph graph = build_sentence_graph(model, utterances[i].words, options.graph);
        if (graph.minimum_frames() > utterances[i].features.rows()) return;
        decodings[i] = decode_features(scorer, graph, utterances[i].features, utterances[i].digital_silence,
                                       model.hmms[phonetics::kSilence].states);
      },
      options.threads);
  return decodings;
}

// What align() checks, per utterance that fits: the transcript's score (of `decodings`, the
// model's best alignments) and how far it falls below free phone recognition, the transcript
// scored on the phone HMMs as recognition is (Aligner::align does the same).
struct UtteranceFigures {
  std::vector<double> scores, mismatches, local_mismatches;
};
UtteranceFigures utterance_figures(const AcousticModel& model, const StateScorer& scorer,
                                   std::span<const TrainingUtterance> utterances,
                                   const std::vector<Decoding>& decodings, const TrainingOptions& options) {
  UtteranceFigures figures;
  for (const Decoding& d : decodings)
    if (d.found) figures.scores.push_back(d.score());
  TrainingOptions phone_hmms_only = options;
  phone_hmms_only.graph.word_hmms = false;
  const std::vector<Decoding> phone_decodings =
      model.word_hmms.empty() ? decodings : decode_utterances(model, scorer, utterances, phone_hmms_only);
  const HmmGraph loop = build_phone_loop(model);
  const int window = local_mismatch_window(parse_htk_config(model.feature_config).target_rate * 1e-7);
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> mismatch(utterances.size(), kNone), local(utterances.size(), kNone);
  parallel_for(
      utterances.size(),
      [&](std::size_t i) {
        if (!phone_decodings[i].found) return;
        const Decoding free = decode_features(scorer, loop, utterances[i].features, utterances[i].digital_silence,
                                              model.hmms[phonetics::kSilence].states);
        if (!free.found) return;
        mismatch[i] = free.score() - phone_decodings[i].score();
        local[i] = local_mismatch(free, phone_decodings[i], window);
      },
      options.threads);
  std::erase_if(mismatch, [](double m) { return std::isnan(m); });
  std::erase_if(local, [](double m) { return std::isnan(m); });
  figures.mismatches = std::move(mismatch);
  figures.local_mismatches = std::move(local);
  return figures;
}

// The phone sequence of each utterance's best alignment gives the phone bigram, and its
// per-frame scores the model's score statistics.
void finish_model(AcousticModel& model, std::span<const TrainingUtterance> utterances, const TrainingOptions& options) {
  const StateScorer scorer(model);
  const std::vector<Decoding> decodings = decode_utterances(model, scorer, utterances, options);
  Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(kBigramSize, kBigramSize);
  for (const Decoding& decoding : decodings) {
    if (!decoding.found) continue;
    int previous = kSentenceBoundary;
    for (const DecodedSegment& segment : decoding.segments) {
      const int phone = segment.segment.phone;
      if (phone == phonetics::kSilence && previous == phonetics::kSilence) continue;  // sp next to SIL is one silence
      counts(previous, phone) += 1.0;
      previous = phone;
    }
    counts(previous, kSentenceBoundary) += 1.0;
  }
  if (std::none_of(decodings.begin(), decodings.end(), [](const Decoding& d) { return d.found; }))
    throw Error("no training utterance could be aligned");
  // Add-k smoothing over the phones that occur; the others stay impossible.
  std::vector<bool> seen(kBigramSize, false);
  seen[kSentenceBoundary] = true;
  for (int p = 0; p < kBigramSize; ++p) seen[p] = seen[p] || counts.row(p).sum() > 0.0 || counts.col(p).sum() > 0.0;
  model.phone_bigram.setConstant(kLogZero);
  for (int p = 0; p < kBigramSize; ++p) {
    if (!seen[p]) continue;
    double total = 0.0;
    for (int q = 0; q < kBigramSize; ++q)
      if (seen[q] && !(q == kSentenceBoundary && p == kSentenceBoundary))
        total += counts(p, q) + options.bigram_smoothing;
    for (int q = 0; q < kBigramSize; ++q)
      if (seen[q] && !(q == kSentenceBoundary && p == kSentenceBoundary))
        model.phone_bigram(p, q) = std::log((counts(p, q) + options.bigram_smoothing) / total);
  }
  // With the finished bigram: the mismatches are against recognition as align() runs it.
  const UtteranceFigures figures = utterance_figures(model, scorer, utterances, decodings, options);
  model.scores = ScoreStatistics::of(figures.scores);
  model.mismatches = ScoreStatistics::of(figures.mismatches);
  model.local_mismatches = ScoreStatistics::of(figures.local_mismatches);
}

}  // namespace

RowMatrix TrainingUtterance::sound_features() const {
  if (digital_silence.empty()) return features;
  RowMatrix sound(std::count(digital_silence.begin(), digital_silence.end(), false), features.cols());
  for (Eigen::Index t = 0, row = 0; t < features.rows(); ++t)
    if (!digital_silence[static_cast<std::size_t>(t)]) sound.row(row++) = features.row(t);
  return sound;
}

void WordHmmOptions::validate() const {
  if (min_count < 1 || min_count > 1000000) throw UsageError("word HMM minimum count must be 1 to 1000000");
  if (states_per_phone < 1 || states_per_phone > 8) throw UsageError("word HMM states per phone must be 1 to 8");
  if (iterations < 1 || iterations > 100) throw UsageError("word HMM iterations must be 1 to 100");
  if (mixtures < 0 || mixtures > 256) throw UsageError("word HMM mixtures must be 0 to 256");
}

void ReferenceTimesOptions::validate() const {
  if (tolerance_frames < 0 || tolerance_frames > 100)
    throw UsageError("reference time tolerance must be 0 to 100 frames");
}

void MapAdaptationOptions::validate() const {
  if (!(prior_weight > 0.0 && prior_weight <= 1e6)) throw UsageError("MAP prior weight must be in (0, 1e6]");
  if (iterations < 1 || iterations > 100) throw UsageError("adaptation iterations must be 1 to 100");
  if (mllr_iterations < 0 || mllr_iterations > 100) throw UsageError("MLLR iterations must be 0 to 100");
  if (mllr_blocks < 1 || mllr_blocks > 1000) throw UsageError("MLLR blocks must be 1 to 1000");
}

void HeldOutOptions::validate() const {
  if (folds < 0 || folds > 100) throw UsageError("held-out folds must be 0 to 100");
  if (min_utterances < 1 || min_utterances > 1000000) throw UsageError("held-out utterances must be 1 to 1000000");
  if (max_corpus < 0) throw UsageError("the largest corpus with held-out statistics must be at least 0");
}

void TrainingOptions::validate() const {
  if (flat_start_iterations < 1 || flat_start_iterations > 100)
    throw UsageError("flat-start iterations must be 1 to 100");
  if (silence_seed_frames < 0 || silence_seed_frames > 1000) throw UsageError("silence seed frames must be 0 to 1000");
  if (max_mixtures < 1 || max_mixtures > 256) throw UsageError("mixtures must be 1 to 256");
  if (topology.states_per_phone < 1 || topology.states_per_phone > 8)
    throw UsageError("states per phone must be 1 to 8");
  if (silence_mixtures < 0 || silence_mixtures > 256) throw UsageError("silence mixtures must be 0 to 256");
  if (iterations_per_split < 1 || iterations_per_split > 100)
    throw UsageError("iterations per mixture split must be 1 to 100");
  if (!(variance_floor_scale > 0.0 && variance_floor_scale <= 1.0))
    throw UsageError("variance floor scale must be in (0, 1]");
  if (!(min_state_occupancy >= 0.0 && min_state_occupancy < 1e6))
    throw UsageError("minimum state occupancy must be >= 0");
  if (!(min_transition_probability > 0.0 && min_transition_probability < 0.1))
    throw UsageError("minimum transition probability must be in (0, 0.1)");
  if (!(bigram_smoothing > 0.0 && bigram_smoothing <= 100.0)) throw UsageError("bigram smoothing must be in (0, 100]");
  word_hmms.validate();
  reference_times.validate();
  adaptation.validate();
  held_out.validate();
  if (word_hmms.mixtures != 0 && word_hmms.mixtures < max_mixtures)
    throw UsageError("word HMM mixtures must be 0 or at least the phones' mixtures");
}

namespace {

// The E-step of a pass: every utterance's statistics summed, in a fixed order.
Accumulators expectation(const AcousticModel& model, std::span<const TrainingUtterance> utterances,
                         const TrainingOptions& options) {
  const StateScorer scorer(model);
  const std::size_t chunks = (utterances.size() + kUtterancesPerChunk - 1) / kUtterancesPerChunk;
  std::vector<Accumulators> partial(chunks, Accumulators(model));
  parallel_for(
      chunks,
      [&](std::size_t c) {
        Workspace ws;
        const std::size_t end = std::min(utterances.size(), (c + 1) * kUtterancesPerChunk);
        for (std::size_t i = c * kUtterancesPerChunk; i < end; ++i)
          accumulate(model, scorer, utterances[i], options, ws, partial[c]);
      },
      options.threads);
  Accumulators total(model);
  for (const Accumulators& a : partial) total.add(a);
  if (total.pass.utterances == 0) throw Error("no training utterance fits its transcript");
  return total;
}

// `model`'s states begin with `prior`'s, component for component (map_reestimate, mllr_reestimate).
void check_prior_states(const AcousticModel& model, const AcousticModel& prior) {
  if (prior.states.size() > model.states.size()) throw Error("internal error: the model lacks the prior's states");
  for (std::size_t s = 0; s < prior.states.size(); ++s)
    if (prior.states[s].components() != model.states[s].components() || prior.states[s].dim() != model.dim())
      throw Error("internal error: the model's states differ from the prior's");
}

}  // namespace

PassStatistics reestimate(AcousticModel& model, std::span<const TrainingUtterance> utterances,
                          const TrainingOptions& options, ReestimationScope scope) {
  const Accumulators total = expectation(model, utterances, options);
  maximise(model, total, options, scope);
  return total.pass;
}

PassStatistics map_reestimate(AcousticModel& model, const AcousticModel& prior,
                              std::span<const TrainingUtterance> utterances, const TrainingOptions& options,
                              ReestimationScope scope) {
  check_prior_states(model, prior);
  const Accumulators total = expectation(model, utterances, options);
  maximise(model, total, options, scope, &prior);
  return total.pass;
}

PassStatistics mllr_reestimate(AcousticModel& model, const AcousticModel& prior,
                               std::span<const TrainingUtterance> utterances, const TrainingOptions& options) {
  check_prior_states(model, prior);
  if (model.states.size() != prior.states.size()) throw Error("internal error: MLLR of a model with word HMMs");
  const Accumulators total = expectation(model, utterances, options);
  const std::vector<Eigen::MatrixXd> transforms = estimate_mllr(prior, total, options.adaptation);
  const std::vector<int> class_of = regression_classes(prior, options.adaptation.mllr_silence_class);
  model = prior;
  for (std::size_t s = 0; s < prior.states.size(); ++s) {
    const Eigen::MatrixXd& W = transforms[static_cast<std::size_t>(class_of[s])];
    RowMatrix& means = model.states[s].means;
    means = (prior.states[s].means * W.rightCols(W.rows()).transpose()).rowwise() + W.col(0).transpose();
  }
  return total.pass;
}

void split_mixtures(AcousticModel& model, int components, int silence_components, std::size_t first_state) {
  const std::vector<int>& silence = model.hmms[phonetics::kSilence].states;
  for (std::size_t s = first_state; s < model.states.size(); ++s) {
    DiagonalGmm& g = model.states[s];
    const bool is_silence = std::find(silence.begin(), silence.end(), static_cast<int>(s)) != silence.end();
    const int target = is_silence && silence_components > 0 ? std::min(components, silence_components) : components;
    while (g.components() < target) {
      Eigen::Index heaviest = 0;
      g.weights.maxCoeff(&heaviest);
      const Eigen::Index K = g.components();
      g.weights.conservativeResize(K + 1);
      g.means.conservativeResize(K + 1, Eigen::NoChange);
      g.variances.conservativeResize(K + 1, Eigen::NoChange);
      const Eigen::RowVectorXd offset = 0.2 * g.variances.row(heaviest).cwiseSqrt();
      g.weights[heaviest] *= 0.5;
      g.weights[K] = g.weights[heaviest];
      g.variances.row(K) = g.variances.row(heaviest);
      g.means.row(K) = g.means.row(heaviest) - offset;
      g.means.row(heaviest) += offset;
    }
  }
}

// Pronunciations in lexicographic order. An element-wise predicate instead of vector's operator<,
// which GCC 12 compiles to a memcmp it then warns about (-Wstringop-overread, a false positive).
struct PronunciationOrder {
  bool operator()(const std::vector<phonetics::PhoneId>& a, const std::vector<phonetics::PhoneId>& b) const {
    return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(),
                                        [](phonetics::PhoneId x, phonetics::PhoneId y) { return x < y; });
  }
};

std::size_t add_word_hmms(AcousticModel& model, std::span<const TrainingUtterance> utterances,
                          const TrainingOptions& options) {
  const WordHmmOptions& word_options = options.word_hmms;
  word_options.validate();
  // How often the best alignments use each pronunciation (the variant the path went through).
  std::map<std::vector<phonetics::PhoneId>, int, PronunciationOrder> uses;
  for (const Decoding& decoding : decode_utterances(model, StateScorer(model), utterances, options)) {
    std::vector<phonetics::PhoneId> phones;
    int word = -1;
    for (const DecodedSegment& decoded : decoding.segments) {
      if (decoded.segment.word != word) {
        if (!phones.empty()) ++uses[phones];
        phones.clear();
        word = decoded.segment.word;
      }
      if (word >= 0) phones.push_back(decoded.segment.phone);
    }
    if (!phones.empty()) ++uses[phones];
  }
  const int K = word_options.states_per_phone;
  const double lowest = options.min_transition_probability;
  std::size_t added = 0;
  for (const auto& [pronunciation, count] : uses) {
    if (count < word_options.min_count || model.find_word_hmm(pronunciation) >= 0) continue;
    WordHmm word{pronunciation, K, {}};
    const int S = K * static_cast<int>(pronunciation.size());
    word.hmm.transitions = Eigen::MatrixXd::Zero(S + 2, S + 2);
    word.hmm.transitions(0, 1) = 1.0;
    for (std::size_t i = 0; i < pronunciation.size(); ++i) {
      const PhoneHmm& phone = model.hmms[pronunciation[i]];
      const int M = phone.emitting();
      double expected_frames = 0.0;  // of the phone HMM, its skips left aside
      for (int m = 1; m <= M; ++m) expected_frames += 1.0 / std::max(1.0 - phone.transitions(m, m), lowest);
      const double stay = std::clamp(1.0 - K / expected_frames, lowest, 1.0 - lowest);
      for (int j = 0; j < K; ++j) {
        const int source = phone.states[static_cast<std::size_t>((2 * j + 1) * M / (2 * K))];
        word.hmm.states.push_back(static_cast<int>(model.states.size()));
        const DiagonalGmm clone = model.states[source];
        model.states.push_back(clone);
        const int s = static_cast<int>(i) * K + j + 1;
        word.hmm.transitions(s, s) = stay;
        word.hmm.transitions(s, s + 1) = 1.0 - stay;
      }
    }
    const auto at = std::lower_bound(
        model.word_hmms.begin(), model.word_hmms.end(), word,
        [](const WordHmm& a, const WordHmm& b) { return PronunciationOrder{}(a.pronunciation, b.pronunciation); });
    model.word_hmms.insert(at, std::move(word));
    ++added;
  }
  return added;
}

namespace {

// The utterances that can teach anything: a transcript, sound, and enough frames for the
// transcript in `shape`'s topology. The others are left out with a warning.
std::vector<TrainingUtterance> usable_utterances(std::span<const TrainingUtterance> utterances,
                                                 const TrainingOptions& options, const AcousticModel& shape) {
  std::vector<TrainingUtterance> usable;
  for (const TrainingUtterance& u : utterances) {
    if (u.words.empty()) {
      warn("{}: empty transcript, left out of training", u.id);
    } else if (!u.digital_silence.empty() &&
               std::find(u.digital_silence.begin(), u.digital_silence.end(), false) == u.digital_silence.end()) {
      warn("{}: digital silence throughout, left out of training", u.id);
    } else if (build_sentence_graph(shape, u.words, options.graph).minimum_frames() > u.features.rows()) {
      warn("{}: transcript too long for its {} frames, left out of training", u.id, u.features.rows());
    } else {
      usable.push_back(u);
    }
  }
  if (usable.empty()) throw Error("no training utterance has a transcript that fits its audio");
  return usable;
}

// The prototype at the global mean and variance, SIL seeded from the utterances' edges.
AcousticModel flat_start(std::span<const TrainingUtterance> usable, const TrainingOptions& options) {
  const auto [mean, variance] = global_moments(usable);
  AcousticModel model =
      AcousticModel::prototype(mean, variance, options.variance_floor_scale * variance, options.topology);
  if (options.silence_seed_frames > 0) {
    std::vector<TrainingUtterance> edges;
    for (const TrainingUtterance& u : usable) {
      // The first and last frames with sound: digital silence says nothing of the room's.
      const RowMatrix sound = u.sound_features();
      const Eigen::Index n = std::min<Eigen::Index>(options.silence_seed_frames, sound.rows() / 4);
      if (n == 0) continue;
      TrainingUtterance edge;
      edge.features.resize(2 * n, sound.cols());
      edge.features << sound.topRows(n), sound.bottomRows(n);
      edges.push_back(std::move(edge));
    }
    if (!edges.empty()) {
      const auto [silence_mean, silence_variance] = global_moments(edges);
      for (int s : model.hmms[phonetics::kSilence].states) {
        model.states[s].means.row(0) = silence_mean.transpose();
        model.states[s].variances.row(0) = silence_variance.cwiseMax(model.variance_floor).transpose();
      }
    }
  }
  return model;
}

// `prior` without its word HMMs and their states: the phone HMMs and sp.
AcousticModel phone_hmms_of(const AcousticModel& prior) {
  AcousticModel model = prior;
  model.word_hmms.clear();
  model.boundary_corrections = {};
  std::vector<int> renumbered(prior.states.size(), -1);
  model.states.clear();
  for (PhoneHmm& hmm : model.hmms)
    for (int& s : hmm.states) {
      if (renumbered[static_cast<std::size_t>(s)] < 0) {
        renumbered[static_cast<std::size_t>(s)] = static_cast<int>(model.states.size());
        model.states.push_back(prior.states[static_cast<std::size_t>(s)]);
      }
      s = renumbered[static_cast<std::size_t>(s)];
    }
  return model;
}

// Training proper on usable utterances: from the flat start, or adapted from `prior` (phone HMMs
// only: phone_hmms_of()) when given, by the MLLR passes and then MAP against the transformed
// prior; then the word HMMs; then the bigram and the training statistics.
AcousticModel train_usable(std::span<const TrainingUtterance> usable, const TrainingOptions& options,
                           const std::string& feature_config, const AcousticModel* prior,
                           const TrainingProgress& progress, bool verbose) {
  // Mixture sizes per pass: the phone passes, then the word HMMs' at the phones' size and
  // splitting up to theirs.
  std::vector<int> schedule;
  AcousticModel model = prior != nullptr ? *prior : flat_start(usable, options);
  int phone_mixtures = options.max_mixtures;
  const int mllr_passes = prior != nullptr ? options.adaptation.mllr_iterations : 0;
  std::optional<AcousticModel> transformed_prior;  // MAP's prior once the MLLR passes are done
  if (prior != nullptr) {
    phone_mixtures = 1;
    for (const DiagonalGmm& g : model.states)
      phone_mixtures = std::max(phone_mixtures, static_cast<int>(g.components()));
    schedule.assign(static_cast<std::size_t>(mllr_passes + options.adaptation.iterations), phone_mixtures);
  } else {
    model.feature_config = feature_config;
    schedule.assign(static_cast<std::size_t>(options.flat_start_iterations), 1);
    for (int k = 2; k / 2 < options.max_mixtures; k *= 2)
      for (int i = 0; i < options.iterations_per_split; ++i) schedule.push_back(std::min(k, options.max_mixtures));
  }
  const int phone_passes = static_cast<int>(schedule.size());
  const WordHmmOptions& words = options.word_hmms;
  if (words.enabled) {
    const int word_mixtures = std::max(words.mixtures, phone_mixtures);
    for (int i = 0; i < words.iterations; ++i) schedule.push_back(phone_mixtures);
    for (int k = 2 * phone_mixtures; k / 2 < word_mixtures; k *= 2)
      for (int i = 0; i < options.iterations_per_split; ++i) schedule.push_back(std::min(k, word_mixtures));
  }
  const int passes = static_cast<int>(schedule.size());
  std::size_t first_word_state = model.states.size();
  for (int pass = 0; pass < passes; ++pass) {
    if (pass == phone_passes) {
      first_word_state = model.states.size();
      const std::size_t added = add_word_hmms(model, usable, options);
      if (verbose) info("{} word HMMs, for the pronunciations used at least {} times", added, words.min_count);
    } else if (pass > 0 && schedule[pass] > schedule[pass - 1]) {
      split_mixtures(model, schedule[pass], options.silence_mixtures, pass > phone_passes ? first_word_state : 0);
    }
    const ReestimationScope scope =
        pass < phone_passes ? ReestimationScope::everything : ReestimationScope::word_hmms_and_silence;
    if (prior != nullptr && pass == mllr_passes) transformed_prior = model;
    // Once word HMMs exist, the phones are frozen and SIL has data enough for maximum likelihood.
    const PassStatistics stats = pass < mllr_passes ? mllr_reestimate(model, *prior, usable, options)
                                 : prior != nullptr && pass < phone_passes
                                     ? map_reestimate(model, *transformed_prior, usable, options, scope)
                                     : reestimate(model, usable, options, scope);
    if (progress) progress(pass + 1, passes, schedule[pass], stats.log_likelihood / static_cast<double>(stats.frames));
  }
  finish_model(model, usable, options);
  return model;
}

// The utterances, each with the next one's words (the last with the first's): wrong transcripts
// of the same kind of sentence. An utterance whose next one has its own words is left out.
std::vector<TrainingUtterance> with_next_transcripts(std::span<const TrainingUtterance> utterances) {
  std::vector<TrainingUtterance> misread;
  if (utterances.size() < 2) return misread;
  for (std::size_t i = 0; i < utterances.size(); ++i) {
    const TrainingUtterance& next = utterances[(i + 1) % utterances.size()];
    if (next.words == utterances[i].words) continue;
    TrainingUtterance wrong = utterances[i];
    wrong.words = next.words;
    wrong.word_frames.clear();
    misread.push_back(std::move(wrong));
  }
  return misread;
}

// Replaces `model`'s score and mismatch statistics by those of held-out folds (HeldOutOptions),
// each fold's models trained by train_usable() as `model` was.
void measure_held_out(AcousticModel& model, std::span<const TrainingUtterance> usable, const TrainingOptions& options,
                      const std::string& feature_config, const AcousticModel* prior) {
  const std::size_t folds = std::min(static_cast<std::size_t>(options.held_out.folds), usable.size());
  if (folds < 2 || usable.size() > static_cast<std::size_t>(options.held_out.max_corpus)) return;
  UtteranceFigures held_out;
  std::vector<double> wrong_local_mismatches;
  std::size_t measured = 0;
  for (std::size_t fold = 0; fold < folds && measured < static_cast<std::size_t>(options.held_out.min_utterances);
       ++fold) {
    std::vector<TrainingUtterance> training, testing;
    for (std::size_t i = 0; i < usable.size(); ++i) (i % folds == fold ? testing : training).push_back(usable[i]);
    const AcousticModel fold_model = train_usable(training, options, feature_config, prior, {}, false);
    const StateScorer scorer(fold_model);
    const UtteranceFigures figures = utterance_figures(
        fold_model, scorer, testing, decode_utterances(fold_model, scorer, testing, options), options);
    held_out.scores.insert(held_out.scores.end(), figures.scores.begin(), figures.scores.end());
    held_out.mismatches.insert(held_out.mismatches.end(), figures.mismatches.begin(), figures.mismatches.end());
    held_out.local_mismatches.insert(held_out.local_mismatches.end(), figures.local_mismatches.begin(),
                                     figures.local_mismatches.end());
    const std::vector<TrainingUtterance> misread = with_next_transcripts(testing);
    const UtteranceFigures wrong = utterance_figures(fold_model, scorer, misread,
                                                     decode_utterances(fold_model, scorer, misread, options), options);
    wrong_local_mismatches.insert(wrong_local_mismatches.end(), wrong.local_mismatches.begin(),
                                  wrong.local_mismatches.end());
    measured += testing.size();
  }
  if (held_out.scores.size() < 2 || held_out.mismatches.size() < 2) {
    warn("too few held-out utterances fit their transcripts: the refusal checks use the training utterances' figures");
    return;
  }
  model.scores = ScoreStatistics::of(held_out.scores);
  model.mismatches = ScoreStatistics::of(held_out.mismatches);
  model.local_mismatches = ScoreStatistics::of(held_out.local_mismatches);
  model.wrong_local_mismatches = ScoreStatistics::of(wrong_local_mismatches);
  info(
      "refusal statistics from {} held-out utterances: score {:.3f} +- {:.3f}, mismatch {:.3f} +- {:.3f} (most "
      "{:.3f}), "
      "local mismatch {:.3f} +- {:.3f} (most {:.3f}); with another utterance's transcript, local mismatch "
      "{:.3f} +- {:.3f} (least {:.3f}, {} utterances)",
      held_out.mismatches.size(), model.scores.mean, model.scores.stddev, model.mismatches.mean,
      model.mismatches.stddev, model.mismatches.maximum, model.local_mismatches.mean, model.local_mismatches.stddev,
      model.local_mismatches.maximum, model.wrong_local_mismatches.mean, model.wrong_local_mismatches.stddev,
      model.wrong_local_mismatches.minimum, model.wrong_local_mismatches.count);
}

AcousticModel train_checked(std::span<const TrainingUtterance> utterances, const TrainingOptions& options,
                            const std::string& feature_config, const AcousticModel* prior,
                            const TrainingProgress& progress) {
  options.validate();
  if (utterances.empty()) throw Error("no training utterances");
  std::optional<AcousticModel> phones;  // of the prior
  if (prior != nullptr) {
    for (const TrainingUtterance& u : utterances)
      if (u.features.cols() != prior->dim())
        throw Error(fmt::format("utterance {} has features of {} dimensions, the prior model {}", u.id,
                                u.features.cols(), prior->dim()));
    if (options.adaptation.mllr_iterations > 0) check_mllr_blocks(options.adaptation, prior->dim());
    phones = phone_hmms_of(*prior);
  }
  const auto [mean, variance] = global_moments(utterances);
  const std::vector<TrainingUtterance> usable = usable_utterances(
      utterances, options, phones ? *phones : AcousticModel::prototype(mean, variance, variance, options.topology));
  const AcousticModel* start = phones ? &*phones : nullptr;
  AcousticModel model = train_usable(usable, options, feature_config, start, progress, true);
  measure_held_out(model, usable, options, feature_config, start);
  return model;
}

}  // namespace

AcousticModel train_acoustic_model(std::span<const TrainingUtterance> utterances, const TrainingOptions& options,
                                   const std::string& feature_config, const TrainingProgress& progress) {
  return train_checked(utterances, options, feature_config, nullptr, progress);
}

AcousticModel adapt_acoustic_model(const AcousticModel& prior, std::span<const TrainingUtterance> utterances,
                                   const TrainingOptions& options, const TrainingProgress& progress) {
  return train_checked(utterances, options, prior.feature_config, &prior, progress);
}

}  // namespace lipmotion::align
