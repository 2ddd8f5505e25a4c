// Forward-backward and Viterbi over a compiled HmmGraph, in the log domain, on precomputed
// emissions. The passes allocate nothing once their workspaces have grown to the utterance's
// size (frames x nodes), so a trainer or aligner reuses one workspace per thread.
#pragma once

#include <limits>
#include <vector>

#include "align/emissions.hpp"
#include "align/graph.hpp"

namespace lipmotion::align {

inline constexpr double kLogZero = -std::numeric_limits<double>::infinity();

// log(exp(a) + exp(b)) without overflow; either may be -inf.
inline double log_add(double a, double b) {
  if (a < b) std::swap(a, b);
  if (b == kLogZero) return a;
  return a + std::log1p(std::exp(b - a));
}

struct ForwardBackwardWorkspace {
  RowMatrix alpha;  // frames x nodes: log p(x_0..x_t, node at t)
  RowMatrix beta;   // frames x nodes: log p(x_t+1..x_T-1 | node at t)
};

// Fills alpha and returns log p(X) over all paths (kLogZero when no path fits the frames).
double forward(const HmmGraph& graph, const Emissions& emissions, RowMatrix& alpha);
void backward(const HmmGraph& graph, const Emissions& emissions, RowMatrix& beta);

struct ViterbiWorkspace {
  RowMatrix score;  // frames x nodes: best log-probability of a path ending there
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> came_by;  // arc index, or -1 - initial arc
};

struct ViterbiPath {
  double log_prob = kLogZero;        // of the best path, transitions included; kLogZero: none fits
  std::vector<int> nodes;            // one per frame
  std::vector<bool> starts_segment;  // per frame: a new phone instance begins here
};

ViterbiPath viterbi(const HmmGraph& graph, const Emissions& emissions, ViterbiWorkspace& workspace);

}  // namespace lipmotion::align
