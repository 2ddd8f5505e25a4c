// The Viterbi path read back as phone segments with frame ranges, and its acoustic score.
#pragma once

#include <vector>

#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"

namespace lipmotion::align {

struct DecodedSegment {
  Segment segment;
  int first_frame = 0;
  int end_frame = 0;  // one past the last
};

struct Decoding {
  bool found = false;  // false: no path fits the frames
  std::vector<DecodedSegment> segments;
  double log_prob = kLogZero;        // of the path, transitions included
  double acoustic_log_likelihood = 0;  // summed over frames
  // Mean over the frames of words of (their state's log-likelihood - the best SIL state's):
  // how much better speech explains them than silence does. NaN when no frame is in a word or
  // the graph has no SIL state.
  double speech_margin = 0.0;
  double score(Eigen::Index frames) const { return acoustic_log_likelihood / static_cast<double>(frames); }
};

// `silence_states` are the model's SIL states (for the speech margin).
Decoding decode(const HmmGraph& graph, const Emissions& emissions, ViterbiWorkspace& workspace,
                const std::vector<int>& silence_states);

}  // namespace lipmotion::align
