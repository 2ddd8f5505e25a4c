#include "align/hmm_algorithms.hpp"

#include <algorithm>
#include <cmath>

namespace lipmotion::align {
namespace {

// log-sum-exp of a few terms given as a callable over [0, count): finds the top term first so
// that only one exp per term is needed.
template <typename Term>
double log_sum(int count, Term term) {
  double top = kLogZero;
  for (int i = 0; i < count; ++i) top = std::max(top, term(i));
  if (top == kLogZero) return kLogZero;
  double sum = 0.0;
  for (int i = 0; i < count; ++i) sum += std::exp(term(i) - top);
  return top + std::log(sum);
}

}  // namespace

double forward(const HmmGraph& graph, const Emissions& emissions, RowMatrix& alpha) {
  const Eigen::Index T = emissions.frames();
  const int N = graph.node_count();
  alpha.resize(T, N);
  if (T == 0) return kLogZero;
  alpha.row(0).setConstant(kLogZero);
  for (const GraphArc& arc : graph.initial_arcs) alpha(0, arc.to) = log_add(alpha(0, arc.to), arc.log_prob);
  for (int j = 0; j < N; ++j) alpha(0, j) += emissions.node(0, j);
  for (Eigen::Index t = 1; t < T; ++t) {
    const double* previous = alpha.row(t - 1).data();
    double* current = alpha.row(t).data();
    for (int j = 0; j < N; ++j) {
      const auto in = graph.incoming(j);
      const double reach = log_sum(static_cast<int>(in.size()), [&](int k) {
        const GraphArc& arc = graph.arcs[in[k]];
        return previous[arc.from] + arc.log_prob;
      });
      current[j] = reach == kLogZero ? kLogZero : reach + emissions.node(t, j);
    }
  }
  const double* last = alpha.row(T - 1).data();
  return log_sum(static_cast<int>(graph.final_arcs.size()), [&](int k) {
    const GraphArc& arc = graph.final_arcs[k];
    return last[arc.from] + arc.log_prob;
  });
}

void backward(const HmmGraph& graph, const Emissions& emissions, RowMatrix& beta) {
  const Eigen::Index T = emissions.frames();
  const int N = graph.node_count();
  beta.resize(T, N);
  if (T == 0) return;
  beta.row(T - 1).setConstant(kLogZero);
  for (const GraphArc& arc : graph.final_arcs) beta(T - 1, arc.from) = log_add(beta(T - 1, arc.from), arc.log_prob);
  for (Eigen::Index t = T - 2; t >= 0; --t) {
    const double* next = beta.row(t + 1).data();
    double* current = beta.row(t).data();
    for (int i = 0; i < N; ++i) {
      const auto out = graph.outgoing(i);
      current[i] = log_sum(static_cast<int>(out.size()), [&](int k) {
        const GraphArc& arc = graph.arcs[out[k]];
        return arc.log_prob + emissions.node(t + 1, arc.to) + next[arc.to];
      });
    }
  }
}

ViterbiPath viterbi(const HmmGraph& graph, const Emissions& emissions, ViterbiWorkspace& workspace) {
  const Eigen::Index T = emissions.frames();
  const int N = graph.node_count();
  RowMatrix& score = workspace.score;
  auto& came_by = workspace.came_by;
  score.resize(T, N);
  came_by.resize(T, N);
  ViterbiPath path;
  if (T == 0) return path;
  score.row(0).setConstant(kLogZero);
  came_by.row(0).setConstant(-1);
  for (std::size_t k = 0; k < graph.initial_arcs.size(); ++k) {
    const GraphArc& arc = graph.initial_arcs[k];
    if (arc.log_prob > score(0, arc.to)) {
      score(0, arc.to) = arc.log_prob;
      came_by(0, arc.to) = -1 - static_cast<int>(k);
    }
  }
  for (int j = 0; j < N; ++j) score(0, j) += emissions.node(0, j);
  for (Eigen::Index t = 1; t < T; ++t) {
    const double* previous = score.row(t - 1).data();
    double* current = score.row(t).data();
    int* back = came_by.row(t).data();
    for (int j = 0; j < N; ++j) {
      double best = kLogZero;
      int best_arc = -1;
      for (int a : graph.incoming(j)) {
        const double candidate = previous[graph.arcs[a].from] + graph.arcs[a].log_prob;
        if (candidate > best) {
          best = candidate;
          best_arc = a;
        }
      }
      current[j] = best == kLogZero ? kLogZero : best + emissions.node(t, j);
      back[j] = best_arc;
    }
  }
  int node = -1;
  for (const GraphArc& arc : graph.final_arcs) {
    const double candidate = score(T - 1, arc.from) + arc.log_prob;
    if (candidate > path.log_prob) {
      path.log_prob = candidate;
      node = arc.from;
    }
  }
  if (node < 0) return path;
  path.nodes.resize(T);
  path.starts_segment.resize(T);
  for (Eigen::Index t = T - 1; t >= 0; --t) {
    path.nodes[t] = node;
    const int arc = came_by(t, node);
    if (t == 0) {
      path.starts_segment[t] = true;
      break;
    }
    path.starts_segment[t] = graph.arcs[arc].enters_segment;
    node = graph.arcs[arc].from;
  }
  return path;
}

}  // namespace lipmotion::align
