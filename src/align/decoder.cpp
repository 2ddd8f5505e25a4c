#include "align/decoder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lipmotion::align {

Decoding decode(const HmmGraph& graph, const Emissions& emissions, ViterbiWorkspace& workspace,
                const std::vector<int>& silence_states) {
  Decoding result;
  const ViterbiPath path = viterbi(graph, emissions, workspace);
  if (path.nodes.empty()) return result;
  result.found = true;
  result.log_prob = path.log_prob;
  std::vector<int> silence_columns;
  for (std::size_t c = 0; c < emissions.used_states.size(); ++c)
    if (std::find(silence_states.begin(), silence_states.end(), emissions.used_states[c]) != silence_states.end())
      silence_columns.push_back(static_cast<int>(c));
  double margin_sum = 0.0;
  int word_frames = 0;
  const auto T = static_cast<int>(path.nodes.size());
  result.frame_log_likelihood.assign(path.nodes.size(), std::numeric_limits<double>::quiet_NaN());
  for (int t = 0; t < T; ++t) {
    const int node = path.nodes[t];
    const Segment& segment = graph.segments[graph.nodes[node].segment];
    if (path.starts_segment[t]) result.segments.push_back(DecodedSegment{segment, t, t});
    result.segments.back().end_frame = t + 1;
    if (!emissions.digital_silence.empty() && emissions.digital_silence[static_cast<std::size_t>(t)]) continue;
    const double own = emissions.node(t, node);
    result.acoustic_log_likelihood += own;
    result.frame_log_likelihood[static_cast<std::size_t>(t)] = own;
    if (segment.word >= 0 && !silence_columns.empty()) {
      double best_silence = kLogZero;
      for (int c : silence_columns) best_silence = std::max(best_silence, emissions.state_log_likelihood(t, c));
      margin_sum += own - best_silence;
      ++word_frames;
    }
  }
  result.sound_frames = emissions.sound_frames;
  result.speech_margin = word_frames > 0 ? margin_sum / word_frames : std::numeric_limits<double>::quiet_NaN();
  return result;
}

int local_mismatch_window(double frame_shift) {
  return std::max(1, static_cast<int>(std::lround(kLocalMismatchSeconds / frame_shift)));
}

double local_mismatch(const Decoding& free, const Decoding& forced, int window) {
  const std::size_t T = std::min(free.frame_log_likelihood.size(), forced.frame_log_likelihood.size());
  const std::size_t span =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::max(window, 1)), 1, std::max<std::size_t>(T, 1));
  // A window needs half its frames with sound to count (digital silence is no evidence).
  const std::size_t needed = (span + 1) / 2;
  double sum = 0.0, largest = std::numeric_limits<double>::quiet_NaN();
  std::size_t sound = 0;
  const auto difference = [&](std::size_t t, double& value) {
    value = free.frame_log_likelihood[t] - forced.frame_log_likelihood[t];
    return std::isfinite(value);
  };
  for (std::size_t t = 0; t < T; ++t) {
    if (double d; difference(t, d)) {
      sum += d;
      ++sound;
    }
    if (t >= span) {
      if (double d; difference(t - span, d)) {
        sum -= d;
        --sound;
      }
    }
    if (t + 1 >= span && sound >= needed && sound > 0) {
      const double mean = sum / static_cast<double>(sound);
      if (!(largest >= mean)) largest = mean;
    }
  }
  return largest;
}

Decoding decode_features(const StateScorer& scorer, const HmmGraph& graph, const RowMatrix& features,
                         const std::vector<bool>& digital_silence, const std::vector<int>& silence_states) {
  Emissions emissions;
  ViterbiWorkspace workspace;
  compute_emissions(scorer, graph, features, emissions, digital_silence, silence_states);
  return decode(graph, emissions, workspace, silence_states);
}

}  // namespace lipmotion::align
