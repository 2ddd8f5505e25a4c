// The Viterbi path read back as phone segments with frame ranges, and its acoustic score.
#pragma once

#include <limits>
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
  double log_prob = kLogZero;  // of the path, transitions included
  // Summed over the frames with sound (digital silence is no evidence, Emissions), and their number.
  double acoustic_log_likelihood = 0;
  Eigen::Index sound_frames = 0;
  // Per frame, the path's state's log-likelihood; NaN on digital silence.
  std::vector<double> frame_log_likelihood;
  // Mean over the frames of words that have sound of (their state's log-likelihood - the best
  // SIL state's): how much better speech explains them than silence does. NaN when no such frame
  // is in a word or the graph has no SIL state.
  double speech_margin = 0.0;
  // Mean acoustic log-likelihood per frame with sound (NaN when there is none).
  double score() const {
    return sound_frames > 0 ? acoustic_log_likelihood / static_cast<double>(sound_frames)
                            : std::numeric_limits<double>::quiet_NaN();
  }
};

// The span of the local mismatch: about a word.
inline constexpr double kLocalMismatchSeconds = 0.3;

// How far `forced` (a transcript's path) falls below `free` (free recognition's path over the same
// frames) where it falls furthest: the largest mean of free minus forced log-likelihood per frame
// with sound over any `window` consecutive frames (the whole utterance when it is shorter). A
// wrong word in a sentence that is otherwise right shows here, where the mean over the whole
// utterance dilutes it. NaN when no frame has sound.
double local_mismatch(const Decoding& free, const Decoding& forced, int window);
// kLocalMismatchSeconds in frames of `frame_shift` seconds.
int local_mismatch_window(double frame_shift);

// `silence_states` are the model's SIL states (for the speech margin).
Decoding decode(const HmmGraph& graph, const Emissions& emissions, ViterbiWorkspace& workspace,
                const std::vector<int>& silence_states);

// compute_emissions() for `features` (frames of digital silence flagged, or none), then decode(),
// with scratch space of its own: one utterance, one graph.
Decoding decode_features(const StateScorer& scorer, const HmmGraph& graph, const RowMatrix& features,
                         const std::vector<bool>& digital_silence, const std::vector<int>& silence_states);

}  // namespace lipmotion::align
