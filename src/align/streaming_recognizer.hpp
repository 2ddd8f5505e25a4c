// Live phone recognition: audio in, phones out as soon as they are certain. The aligner's phone
// loop (the same graph and bigram as offline `recognize`) decoded by Viterbi one frame at a time
// with partial traceback: a phone is written once every surviving path agrees on it and on the
// phone after it (then it is exactly what offline Viterbi over the whole input would say), and
// at the latest `max_lag_frames` after a frame arrived, when the best path so far decides and
// the paths that disagree are dropped. Nothing is allocated per frame once running.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "align/acoustic_model.hpp"
#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/streaming_features.hpp"
#include "phonetics/alignment.hpp"

namespace lipmotion::align {

// The log-likelihood of every graph node for one feature vector (compute_emissions() one frame
// at a time, into buffers made once).
class FrameEmissions {
 public:
  FrameEmissions(const StateScorer& scorer, const HmmGraph& graph);
  void score(std::span<const double> features, std::span<double> node_log_likelihood);

 private:
  GraphComponents components_;
  Eigen::VectorXd lifted_, component_log_likelihood_, state_log_likelihood_;
};

// Viterbi over a graph, one frame at a time, deciding the path as it goes.
class StreamingViterbi {
 public:
  // `max_lag_frames` >= 1: no frame stays undecided longer than that.
  StreamingViterbi(const HmmGraph& graph, int max_lag_frames);

  // Advances by one frame (its log-likelihood per graph node) and appends to `decided` the
  // segments that just became decided: a segment is decided when the one after it has begun
  // on the decided path. Error when no path reaches this frame.
  void step(std::span<const double> node_log_likelihood, std::vector<DecodedSegment>& decided);
  // End of input: the best path that may end here (as offline Viterbi chooses; the best path
  // so far when none may) decides the rest, which is appended, the last segment ending at
  // frames(). Nothing when no frame came.
  void finish(std::vector<DecodedSegment>& decided);

  std::int64_t frames() const { return frames_; }
  // Frames whose node is decided; the rest (at most max_lag_frames) are not yet.
  std::int64_t decided_frames() const { return decided_; }
  // How often the lag bound decided before the paths agreed.
  std::int64_t forced_decisions() const { return forced_; }
  // The segment under way on the decided path (begun, not ended), or nullptr before the first.
  const Segment* open_segment() const { return open_ ? &graph_.segments[open_segment_] : nullptr; }
  std::int64_t open_segment_first_frame() const { return open_first_frame_; }

 private:
  int& came_by(std::int64_t frame, int node) {
    return came_by_[static_cast<std::size_t>(frame % ring_frames_) * static_cast<std::size_t>(nodes_) + static_cast<std::size_t>(node)];
  }
  int predecessor(std::int64_t frame, int node) { return graph_.arcs[static_cast<std::size_t>(came_by(frame, node))].from; }
  // The node at `frame` on the path that is at `node` at the last frame.
  int ancestor(int node, std::int64_t frame);
  // Decides frames decided_ … last, the path there being at `node` at `last`.
  void decide(std::int64_t last, int node, std::vector<DecodedSegment>& decided);

  const HmmGraph& graph_;
  int nodes_;
  int max_lag_;
  std::int64_t ring_frames_;
  std::vector<int> came_by_;  // ring of frames x nodes: arc index, or -1 - initial arc at frame 0
  std::vector<double> score_, next_score_;
  std::vector<int> frontier_, next_frontier_, mark_;
  int stamp_ = 0;
  std::vector<int> path_;  // nodes of the frames being decided
  std::int64_t frames_ = 0, decided_ = 0, forced_ = 0;
  bool open_ = false;
  int open_segment_ = 0;
  std::int64_t open_first_frame_ = 0;
};

struct StreamingRecognizerOptions {
  PhoneLoopOptions loop;
  CausalMeanOptions mean;
  int max_lag_frames = 20;  // 200 ms at 10 ms frames
  void validate() const;    // UsageError when out of range
};

// A recognised phone and when it could be written: the audio time (seconds from the stream's
// first sample) by which the samples that decided it had arrived.
struct LivePhone {
  PhoneInterval phone;
  double decided_at = 0.0;
  bool at_end = false;  // decided by the end of the input, not by the audio
};

// The mean-normalised static cepstra the model expects in silence: its SIL states' means,
// weighted by the mixture weights, over the first `dimensions` feature columns.
Eigen::VectorXd silence_cepstra(const AcousticModel& model, int dimensions);

class StreamingRecognizer {
 public:
  // `features`: the model's feature configuration (its TARGETKIND's _Z becomes the causal mean).
  StreamingRecognizer(const AcousticModel& model, const MfccOptions& features, const StreamingRecognizerOptions& options);

  int sample_rate() const { return features_.options().sample_rate; }
  // Samples at sample_rate() in 16-bit units; appends to `phones` each phone they decide, in
  // time order, neighbouring silences merged (as offline recognition writes them), except that a
  // silence is written in pieces once max_lag_frames of it are decided, so that a listener sees
  // time pass during a pause rather than waiting for the speech after it.
  void push(std::span<const float> samples, std::vector<LivePhone>& phones);
  // End of input: the remaining phones, the last ending at the end of the audio.
  void finish(std::vector<LivePhone>& phones);

  std::int64_t frames() const { return viterbi_.frames(); }
  std::int64_t forced_decisions() const { return viterbi_.forced_decisions(); }
  double audio_seconds() const { return static_cast<double>(features_.samples_pushed()) / sample_rate(); }

 private:
  void decode_ready_frames(std::vector<LivePhone>& phones);
  void take_decided(std::vector<LivePhone>& phones, double decided_at, bool at_end);

  StateScorer scorer_;
  HmmGraph graph_;
  StreamingFeatures features_;
  FrameEmissions emissions_;
  StreamingViterbi viterbi_;
  double frame_shift_;
  int max_lag_frames_;
  std::vector<double> row_, node_log_likelihood_;
  std::vector<DecodedSegment> decided_;
  bool pending_ = false;  // a decided phone held back: a silence that the next may extend
  PhoneInterval pending_phone_;
  double silence_written_until_ = 0.0;  // a long silence is written in pieces: up to here
};

}  // namespace lipmotion::align
