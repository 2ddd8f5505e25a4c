#include "align/emissions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "align/hmm_algorithms.hpp"
#include "core/error.hpp"

namespace lipmotion::align {

StateScorer::StateScorer(const AcousticModel& model) : dim_(model.dim()) {
  first_.push_back(0);
  for (const DiagonalGmm& g : model.states) first_.push_back(first_.back() + static_cast<int>(g.components()));
  forms_.resize(first_.back(), 2 * dim_);
  constants_.resize(first_.back());
  const double log_two_pi = std::log(2.0 * std::numbers::pi);
  for (std::size_t s = 0; s < model.states.size(); ++s) {
    const DiagonalGmm& g = model.states[s];
    for (Eigen::Index k = 0; k < g.components(); ++k) {
      const Eigen::Index row = first_[s] + k;
      const auto mean = g.means.row(k).array();
      const auto precision = g.variances.row(k).array().inverse();
      forms_.row(row).head(dim_) = mean * precision;
      forms_.row(row).tail(dim_) = -0.5 * precision;
      constants_[row] =
          std::log(g.weights[k]) - 0.5 * (static_cast<double>(dim_) * log_two_pi +
                                          g.variances.row(k).array().log().sum() + (mean.square() * precision).sum());
    }
  }
}

GraphComponents gather_components(const StateScorer& scorer, const HmmGraph& graph) {
  GraphComponents out;
  // Columns for the distinct states, in order of first use.
  std::vector<int> column_of_state(static_cast<std::size_t>(scorer.state_count()), -1);
  out.column_of_node.resize(graph.nodes.size());
  for (std::size_t n = 0; n < graph.nodes.size(); ++n) {
    if (graph.nodes[n].state < 0 || graph.nodes[n].state >= scorer.state_count())
      throw Error("internal error: graph state outside the model");
    int& column = column_of_state[graph.nodes[n].state];
    if (column < 0) {
      column = static_cast<int>(out.used_states.size());
      out.used_states.push_back(graph.nodes[n].state);
    }
    out.column_of_node[n] = column;
  }
  out.component_offsets.assign(1, 0);
  for (int s : out.used_states)
    out.component_offsets.push_back(out.component_offsets.back() + scorer.component_count(s));
  const int M = out.component_offsets.back();
  out.forms.resize(M, 2 * scorer.dim());
  out.constants.resize(M);
  for (std::size_t c = 0; c < out.used_states.size(); ++c) {
    const int s = out.used_states[c];
    out.forms.middleRows(out.component_offsets[c], scorer.component_count(s)) =
        scorer.linear_forms().middleRows(scorer.first_component(s), scorer.component_count(s));
    out.constants.segment(out.component_offsets[c], scorer.component_count(s)) =
        scorer.constants().segment(scorer.first_component(s), scorer.component_count(s));
  }
  return out;
}

std::pair<Eigen::Index, Eigen::Index> sound_bounds(const std::vector<bool>& digital_silence) {
  const auto first = std::find(digital_silence.begin(), digital_silence.end(), false);
  if (first == digital_silence.end()) return {0, 0};
  const auto last = std::find(digital_silence.rbegin(), digital_silence.rend(), false);
  return {static_cast<Eigen::Index>(first - digital_silence.begin()),
          static_cast<Eigen::Index>(digital_silence.rend() - last)};
}

void compute_emissions(const StateScorer& scorer, const HmmGraph& graph, const RowMatrix& features, Emissions& out,
                       const std::vector<bool>& digital_silence, const std::vector<int>& silence_states) {
  const Eigen::Index D = scorer.dim();
  if (features.cols() != D)
    throw Error("features have " + std::to_string(features.cols()) + " dimensions, the aligner model " +
                std::to_string(D));
  if (!digital_silence.empty() && digital_silence.size() != static_cast<std::size_t>(features.rows()))
    throw Error("internal error: the digital silence flags do not match the frames");
  GraphComponents components = gather_components(scorer, graph);
  out.used_states = std::move(components.used_states);
  out.column_of_node = std::move(components.column_of_node);
  out.component_offsets = std::move(components.component_offsets);
  const RowMatrix& forms = components.forms;
  const Eigen::VectorXd& constants = components.constants;
  const Eigen::Index T = features.rows();
  RowMatrix lifted(T, 2 * D);
  lifted.leftCols(D) = features;
  lifted.rightCols(D) = features.array().square();
  out.component_log_likelihood.noalias() = lifted * forms.transpose();
  out.component_log_likelihood.rowwise() += constants.transpose();
  out.state_log_likelihood.resize(T, static_cast<Eigen::Index>(out.used_states.size()));
  for (std::size_t c = 0; c < out.used_states.size(); ++c) {
    const int first = out.component_offsets[c];
    const int count = out.component_offsets[c + 1] - first;
    auto block = out.component_log_likelihood.middleCols(first, count);
    if (count == 1) {
      out.state_log_likelihood.col(static_cast<Eigen::Index>(c)) = block.col(0);
      continue;
    }
    const Eigen::VectorXd top = block.rowwise().maxCoeff();
    out.state_log_likelihood.col(static_cast<Eigen::Index>(c)) =
        top.array() + (block.colwise() - top).array().exp().rowwise().sum().log();
  }
  out.digital_silence = digital_silence;
  out.sound_frames = T;
  if (digital_silence.empty()) return;
  const auto [first_sound, end_of_sound] = sound_bounds(digital_silence);
  Eigen::RowVectorXd only_silence =
      Eigen::RowVectorXd::Constant(static_cast<Eigen::Index>(out.used_states.size()), kLogZero);
  for (std::size_t c = 0; c < out.used_states.size(); ++c)
    if (std::find(silence_states.begin(), silence_states.end(), out.used_states[c]) != silence_states.end())
      only_silence[static_cast<Eigen::Index>(c)] = 0.0;
  for (Eigen::Index t = 0; t < T; ++t) {
    if (!digital_silence[static_cast<std::size_t>(t)]) continue;
    --out.sound_frames;
    if (t < first_sound || t >= end_of_sound)
      out.state_log_likelihood.row(t) = only_silence;
    else
      out.state_log_likelihood.row(t).setZero();
  }
}

}  // namespace lipmotion::align
