// Per-frame log-likelihoods of the states a graph uses, computed up front for the whole utterance
// so that the forward, backward and Viterbi passes only add and compare. Each Gaussian's
// log-density is linear in [x, x*x], so all components of all used states come out of one matrix
// product (frames x 2D times 2D x components).
#pragma once

#include <utility>
#include <vector>

#include "align/acoustic_model.hpp"
#include "align/graph.hpp"

namespace lipmotion::align {

// The model's Gaussians as linear forms: log N(x; mu, var) + log w = c + [x, x*x] . [mu/var, -1/(2 var)].
class StateScorer {
 public:
  explicit StateScorer(const AcousticModel& model);
  Eigen::Index dim() const { return dim_; }
  int state_count() const { return static_cast<int>(first_.size()) - 1; }
  int first_component(int state) const { return first_[state]; }
  int component_count(int state) const { return first_[state + 1] - first_[state]; }
  const RowMatrix& linear_forms() const { return forms_; }         // components x 2D
  const Eigen::VectorXd& constants() const { return constants_; }  // components

 private:
  Eigen::Index dim_ = 0;
  std::vector<int> first_;  // per state, then the total
  RowMatrix forms_;
  Eigen::VectorXd constants_;
};

struct Emissions {
  std::vector<int> used_states;  // model state of each column of state_log_likelihood
  // Frames of digital silence (empty: none) between frames with sound carry no evidence: every
  // state's log-likelihood there is 0, the observation marginalised out (missing data), so the
  // neighbouring frames and the transitions decide where the path goes (a stop's closure, a pause).
  // Before the first frame with sound and after the last nothing is being said: only the silence
  // states may be there (log-likelihood 0), every other state is impossible. The component
  // columns of digital silence mean nothing.
  std::vector<bool> digital_silence;
  Eigen::Index sound_frames = 0;    // frames that are not digital silence
  std::vector<int> column_of_node;  // graph node -> column
  RowMatrix state_log_likelihood;   // frames x used states
  // Per used state, its components' columns in component_log_likelihood: [offset[c], offset[c+1]).
  std::vector<int> component_offsets;
  RowMatrix component_log_likelihood;  // frames x components of the used states

  Eigen::Index frames() const { return state_log_likelihood.rows(); }
  double node(Eigen::Index t, int node_index) const { return state_log_likelihood(t, column_of_node[node_index]); }
};

// The Gaussian components of the states a graph uses, gathered so that one product scores them
// all (compute_emissions() for an utterance, FrameEmissions for one frame of a stream).
struct GraphComponents {
  std::vector<int> used_states;        // model state of each column, in order of first use
  std::vector<int> column_of_node;     // graph node -> column
  std::vector<int> component_offsets;  // column c's components: [offset[c], offset[c+1])
  RowMatrix forms;                     // components x 2D (StateScorer::linear_forms())
  Eigen::VectorXd constants;           // components
};
GraphComponents gather_components(const StateScorer& scorer, const HmmGraph& graph);

// [first, end): the frames from the first with sound to the last ([0, 0) when none has sound).
std::pair<Eigen::Index, Eigen::Index> sound_bounds(const std::vector<bool>& digital_silence);

// Fills `out` for `features` (frames x D) and the states of `graph`; `digital_silence` is empty or
// has a flag per frame, `silence_states` are the model's SIL states.
void compute_emissions(const StateScorer& scorer, const HmmGraph& graph, const RowMatrix& features, Emissions& out,
                       const std::vector<bool>& digital_silence = {}, const std::vector<int>& silence_states = {});

}  // namespace lipmotion::align
