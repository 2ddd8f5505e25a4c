#include "align/boundary_refinement.hpp"

#include <cmath>

namespace lipmotion::align {

WordBoundaryPosteriors word_boundary_posteriors(const HmmGraph& graph, const Emissions& emissions, int word_count,
                                                ForwardBackwardWorkspace& workspace) {
  WordBoundaryPosteriors out;
  const Eigen::Index T = emissions.frames();
  const double log_total = forward(graph, emissions, workspace.alpha);
  if (T == 0 || log_total == kLogZero || word_count <= 0) return out;
  backward(graph, emissions, workspace.beta);
  const RowMatrix& alpha = workspace.alpha;
  const RowMatrix& beta = workspace.beta;
  const auto W = static_cast<std::size_t>(word_count);
  out.starts.assign(W, std::vector<double>(static_cast<std::size_t>(T) + 1, 0.0));
  out.ends = out.starts;
  const auto word_of = [&](int node) { return graph.segments[graph.nodes[node].segment].word; };
  // A word starts at t when the path is in it at t but was not at t - 1, and ends at t when it
  // was in it at t - 1 but is not at t: every path crosses each of these once.
  const auto add = [&](int from_word, int to_word, Eigen::Index t, double log_posterior) {
    const double p = std::exp(log_posterior - log_total);
    if (to_word >= 0 && to_word != from_word) out.starts[static_cast<std::size_t>(to_word)][t] += p;
    if (from_word >= 0 && from_word != to_word) out.ends[static_cast<std::size_t>(from_word)][t] += p;
  };
  for (const GraphArc& arc : graph.initial_arcs)
    add(-1, word_of(arc.to), 0, arc.log_prob + emissions.node(0, arc.to) + beta(0, arc.to));
  for (Eigen::Index t = 1; t < T; ++t)
    for (const GraphArc& arc : graph.arcs) {
      const int from_word = word_of(arc.from);
      const int to_word = word_of(arc.to);
      if (from_word == to_word) continue;
      add(from_word, to_word, t, alpha(t - 1, arc.from) + arc.log_prob + emissions.node(t, arc.to) + beta(t, arc.to));
    }
  for (const GraphArc& arc : graph.final_arcs) add(word_of(arc.from), -1, T, alpha(T - 1, arc.from) + arc.log_prob);
  return out;
}

int median_boundary(const std::vector<double>& distribution) {
  double total = 0.0;
  for (const double p : distribution) total += p;
  double cumulative = 0.0;
  for (std::size_t t = 0; t < distribution.size(); ++t) {
    cumulative += distribution[t];
    if (cumulative >= 0.5 * total) return static_cast<int>(t);
  }
  return static_cast<int>(distribution.size()) - 1;
}

void move_to_posterior_medians(phonetics::Alignment& alignment, const WordBoundaryPosteriors& posteriors,
                               double frame_shift) {
  if (posteriors.starts.size() != alignment.words.size()) return;
  move_word_boundaries(alignment, frame_shift, [&](const WordBoundary& boundary) {
    if (boundary.starting_word >= 0)
      return median_boundary(posteriors.starts[static_cast<std::size_t>(boundary.starting_word)]) * frame_shift;
    return median_boundary(posteriors.ends[static_cast<std::size_t>(boundary.ending_word)]) * frame_shift;
  });
}

}  // namespace lipmotion::align
