// Live phone recognition: audio in, phones out as soon as they are certain. The aligner's phone
// loop (the same graph and bigram as offline `recognize`) decoded by Viterbi one frame at a time
// with partial traceback: a phone is written once every surviving path agrees on it and on the
// phone after it (then it is exactly what offline Viterbi over the whole input would say), and
// at the latest `max_lag_frames` after a frame arrived, when the best path so far decides and
// the paths that disagree are dropped. Digital silence is no evidence, or silence where nothing
// can be being said (StreamingRecognizerOptions::digital_gap_frames); a score check writes SIL
// where the audio scores far below the speaker's (ScoreCheckOptions). Nothing is allocated per
// frame once running.
#pragma once

#include <algorithm>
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

  // The nodes of the best path so far at frames decided_frames() … `last` (< frames()), replacing
  // `nodes`' contents: what the decided path will most likely be there, though it may still differ.
  void best_path(std::int64_t last, std::vector<int>& nodes);

  std::int64_t frames() const { return frames_; }
  // Frames whose node is decided; the rest (at most max_lag_frames) are not yet.
  std::int64_t decided_frames() const { return decided_; }
  // How often the lag bound decided before the paths agreed.
  std::int64_t forced_decisions() const { return forced_; }
  // The segment under way on the decided path (begun, not ended), or nullptr before the first.
  const Segment* open_segment() const { return open_ ? &graph_.segments[open_segment_] : nullptr; }
  std::int64_t open_segment_first_frame() const { return open_first_frame_; }
  // The emission (acoustic log-likelihood) of the decided path at each frame that the last
  // step() or finish() decided: frames decided_frames() - size() … decided_frames() - 1.
  std::span<const double> newly_decided_log_likelihoods() const {
    return {newly_decided_.data(), static_cast<std::size_t>(newly_decided_count_)};
  }

 private:
  int& came_by(std::int64_t frame, int node) {
    return came_by_[static_cast<std::size_t>(frame % ring_frames_) * static_cast<std::size_t>(nodes_) +
                    static_cast<std::size_t>(node)];
  }
  int predecessor(std::int64_t frame, int node) {
    return graph_.arcs[static_cast<std::size_t>(came_by(frame, node))].from;
  }
  // The node at `frame` on the path that is at `node` at the last frame.
  int ancestor(int node, std::int64_t frame);
  // Decides frames decided_ … last, the path there being at `node` at `last`.
  void decide(std::int64_t last, int node, std::vector<DecodedSegment>& decided);

  const HmmGraph& graph_;
  int nodes_;
  int max_lag_;
  std::int64_t ring_frames_;
  std::vector<int> came_by_;       // ring of frames x nodes: arc index, or -1 - initial arc at frame 0
  std::vector<double> emissions_;  // ring of frames x nodes, as came_by_
  std::vector<double> newly_decided_;
  std::int64_t newly_decided_count_ = 0;
  std::vector<double> score_, next_score_;
  std::vector<int> frontier_, next_frontier_, mark_;
  int stamp_ = 0;
  std::vector<int> path_;  // nodes of the frames being decided
  std::int64_t frames_ = 0, decided_ = 0, forced_ = 0;
  bool open_ = false;
  int open_segment_ = 0;
  std::int64_t open_first_frame_ = 0;
};

// The live counterpart of `recognize`'s refusal of audio that scores far below the speaker's
// training utterances (RecognizeRequest::max_score_deviations): the mean acoustic log-likelihood
// of the decided path over its last `window_frames` frames with sound, against the model's
// threshold (score_threshold(): its training utterances' mean score less `max_score_deviations`
// standard deviations). While it is below, the phones decided are written as SIL. A window not
// yet full (the stream's first seconds) is judged from an eighth of it on, the threshold's
// distance below the mean widened by sqrt(window_frames / frames in it), as the spread of a mean
// over fewer frames grows: the speaker's speech passes while the window fills, and what is far
// below (another voice, a sweep) is refused within a quarter of a second.
struct ScoreCheckOptions {
  bool enabled = true;
  double max_score_deviations = 8.0;  // as recognize's --max-score-deviations
  int window_frames = 200;            // 2 s at 10 ms frames
  void validate() const;              // UsageError when out of range
};

struct StreamingRecognizerOptions {
  PhoneLoopOptions loop;
  CausalMeanOptions mean;
  ScoreCheckOptions score_check;
  int max_lag_frames = 20;  // 200 ms at 10 ms frames
  // Digital silence after sound is no evidence for the first this many frames of its run (a
  // stop's closure, a synthesiser's gap inside a word: eSpeak NG's last up to 50 ms, 3 frames of
  // zeros), silence after them (a pause, a muted microphone, padding), so that the phone before
  // it ends. (More costs accuracy: a phone slips into the stretch without evidence; measured in
  // docs/experiments/aligner.md, "With the retrained aligner, digital silence and the score check".)
  int digital_gap_frames = 3;
  void validate() const;  // UsageError when out of range
};

// A recognised phone and when it could be written: the audio time (seconds from the stream's
// first sample) by which the samples that decided it had arrived.
struct LivePhone {
  phonetics::PhoneInterval phone;
  double decided_at = 0.0;
  bool at_end = false;   // decided by the end of the input, not by the audio
  bool refused = false;  // a SIL written for what the path said, which the score check refused
};

// The mean-normalised static cepstra the model expects in silence: its SIL states' means,
// weighted by the mixture weights, over the first `dimensions` feature columns.
Eigen::VectorXd silence_cepstra(const AcousticModel& model, int dimensions);

class StreamingRecognizer {
 public:
  // `features`: the model's feature configuration (its TARGETKIND's _Z becomes the causal mean).
  StreamingRecognizer(const AcousticModel& model, const audio::MfccOptions& features,
                      const StreamingRecognizerOptions& options);

  int sample_rate() const { return features_.options().sample_rate; }
  // Samples at sample_rate() in 16-bit units; appends to `phones` each phone they decide, in
  // time order, neighbouring silences merged (as offline recognition writes them), except that a
  // silence is written in pieces once max_lag_frames of it are decided, so that a listener sees
  // time pass during a pause rather than waiting for the speech after it.
  void push(std::span<const float> samples, std::vector<LivePhone>& phones);
  // End of input: the remaining phones, the last ending at the end of the audio.
  void finish(std::vector<LivePhone>& phones);

  // The decided path beyond the phones written so far, up to the last decided frame
  // (decided_seconds()), replacing `out`'s contents: a silence held back (the next phone may
  // extend it) and the phone under way, as they will be written (SIL while the score check
  // refuses; neighbouring silences merged). The path is decided, so frame by frame these are the
  // phones that will be written, long before the phone under way ends; only a change of the score
  // check's verdict before then writes it otherwise.
  void decided_unwritten(std::vector<phonetics::PhoneInterval>& out) const;
  // The audio time (seconds from the first sample) up to which the path is decided.
  double decided_seconds() const { return static_cast<double>(viterbi_.decided_frames()) * frame_shift_; }
  // As decided_unwritten(), then beyond the decided frames the best path so far up to
  // `hold_frames` before the newest frame (likely_seconds()): the phones most likely written
  // there, sooner than the paths agree on them, which the decided path may still revise.
  void likely_unwritten(int hold_frames, std::vector<phonetics::PhoneInterval>& out);
  double likely_seconds(int hold_frames) const {
    return static_cast<double>(std::max(viterbi_.decided_frames(), viterbi_.frames() - hold_frames)) * frame_shift_;
  }

  std::int64_t frames() const { return viterbi_.frames(); }
  std::int64_t forced_decisions() const { return viterbi_.forced_decisions(); }
  double audio_seconds() const { return static_cast<double>(features_.samples_pushed()) / sample_rate(); }
  // Frames of digital silence among frames().
  std::int64_t digital_silence_frames() const { return digital_silence_frames_; }

  // The score check: whether it is on (options, and a model with training score statistics),
  // its threshold for a full window and for the window as it is now, the decided path's mean
  // log-likelihood per frame with sound over the window (NaN before the first such frame), the
  // lowest that has been above the threshold of its moment (+inf before the first judgement;
  // below 0: refused), and whether the phones being decided are refused.
  bool score_check_enabled() const { return score_check_enabled_; }
  double score_threshold() const { return score_threshold_; }
  double window_threshold() const;
  double window_score() const;
  int window_frames() const { return static_cast<int>(window_.size()); }
  double lowest_margin() const { return lowest_margin_; }
  bool refusing() const { return refusing_; }

 private:
  void decode_ready_frames(std::vector<LivePhone>& phones);
  void check_scores();
  void take_decided(std::vector<LivePhone>& phones, double decided_at, bool at_end);

  StateScorer scorer_;
  HmmGraph graph_;
  StreamingFeatures features_;
  FrameEmissions emissions_;
  StreamingViterbi viterbi_;
  double frame_shift_;
  int max_lag_frames_;
  std::vector<double> row_, node_log_likelihood_;
  // A frame of digital silence is no evidence: every node scores 0 there (missing_data_), except
  // before the first frame with sound and after digital_gap_frames of a run, where only SIL's
  // nodes may be (silence_only_).
  std::vector<double> missing_data_, silence_only_;
  int digital_gap_frames_;
  bool heard_sound_ = false;
  std::int64_t digital_run_ = 0;         // frames of digital silence up to the current one
  std::vector<char> frame_no_evidence_;  // ring, as the Viterbi's: digital silence or cut by its edge
  std::int64_t digital_silence_frames_ = 0;
  bool score_check_enabled_;
  double score_mean_, score_threshold_;
  std::vector<double> window_;  // ring of the decided path's last log-likelihoods with sound
  double window_sum_ = 0.0;
  std::size_t window_count_ = 0, window_next_ = 0;
  double lowest_margin_;
  bool refusing_ = false;
  std::vector<DecodedSegment> decided_;
  std::vector<int> best_path_;  // likely_unwritten()'s nodes
  bool pending_ = false;        // a decided phone held back: a silence that the next may extend
  phonetics::PhoneInterval pending_phone_;
  bool pending_refused_ = false;
  double silence_written_until_ = 0.0;  // a long silence is written in pieces: up to here
};

}  // namespace lipmotion::align
