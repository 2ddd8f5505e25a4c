#include "align/streaming_recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "align/aligner.hpp"
#include "align/hmm_algorithms.hpp"
#include "core/error.hpp"

namespace lipmotion::align {

FrameEmissions::FrameEmissions(const StateScorer& scorer, const HmmGraph& graph)
    : components_(gather_components(scorer, graph)),
      lifted_(2 * scorer.dim()),
      component_log_likelihood_(components_.forms.rows()),
      state_log_likelihood_(static_cast<Eigen::Index>(components_.used_states.size())) {}

void FrameEmissions::score(std::span<const double> features, std::span<double> node_log_likelihood) {
  const Eigen::Index D = lifted_.size() / 2;
  if (features.size() != static_cast<std::size_t>(D) || node_log_likelihood.size() != components_.column_of_node.size())
    throw Error("internal error: frame scoring with the wrong sizes");
  const Eigen::Map<const Eigen::VectorXd> x(features.data(), D);
  lifted_.head(D) = x;
  lifted_.tail(D) = x.array().square();
  component_log_likelihood_.noalias() = components_.forms * lifted_;
  component_log_likelihood_ += components_.constants;
  for (std::size_t c = 0; c + 1 < components_.component_offsets.size(); ++c) {
    const int first = components_.component_offsets[c];
    const auto block = component_log_likelihood_.segment(first, components_.component_offsets[c + 1] - first);
    const double top = block.maxCoeff();
    state_log_likelihood_[static_cast<Eigen::Index>(c)] =
        block.size() == 1 ? top : top + std::log((block.array() - top).exp().sum());
  }
  for (std::size_t n = 0; n < node_log_likelihood.size(); ++n)
    node_log_likelihood[n] = state_log_likelihood_[components_.column_of_node[n]];
}

StreamingViterbi::StreamingViterbi(const HmmGraph& graph, int max_lag_frames)
    : graph_(graph),
      nodes_(graph.node_count()),
      max_lag_(max_lag_frames),
      // The undecided frames (at most max_lag + 1 before a forced decision) and the new one.
      ring_frames_(static_cast<std::int64_t>(max_lag_frames) + 2),
      came_by_(static_cast<std::size_t>(ring_frames_) * static_cast<std::size_t>(graph.node_count()), -1),
      emissions_(came_by_.size(), 0.0),
      newly_decided_(static_cast<std::size_t>(ring_frames_), 0.0),
      score_(static_cast<std::size_t>(graph.node_count()), kLogZero),
      next_score_(score_.size(), kLogZero),
      mark_(score_.size(), 0),
      path_(static_cast<std::size_t>(ring_frames_), -1) {
  if (max_lag_frames < 1) throw UsageError("the maximum lag must be at least one frame");
  if (nodes_ == 0) throw Error("internal error: streaming Viterbi over an empty graph");
  frontier_.reserve(score_.size());
  next_frontier_.reserve(score_.size());
}

int StreamingViterbi::ancestor(int node, std::int64_t frame) {
  for (std::int64_t t = frames_ - 1; t > frame; --t) node = predecessor(t, node);
  return node;
}

void StreamingViterbi::decide(std::int64_t last, int node, std::vector<DecodedSegment>& decided) {
  for (std::int64_t t = last; t >= decided_; --t) {
    path_[static_cast<std::size_t>(t - decided_)] = node;
    if (t > 0) node = predecessor(t, node);
  }
  for (std::int64_t t = decided_; t <= last; ++t) {
    const int here = path_[static_cast<std::size_t>(t - decided_)];
    newly_decided_[static_cast<std::size_t>(newly_decided_count_++)] =
        emissions_[static_cast<std::size_t>(t % ring_frames_) * static_cast<std::size_t>(nodes_) +
                   static_cast<std::size_t>(here)];
    const bool starts = t == 0 || graph_.arcs[static_cast<std::size_t>(came_by(t, here))].enters_segment;
    if (!starts) continue;
    if (open_)
      decided.push_back(DecodedSegment{graph_.segments[static_cast<std::size_t>(open_segment_)],
                                       static_cast<int>(open_first_frame_), static_cast<int>(t)});
    open_ = true;
    open_segment_ = graph_.nodes[static_cast<std::size_t>(here)].segment;
    open_first_frame_ = t;
  }
  decided_ = last + 1;
}

void StreamingViterbi::step(std::span<const double> emission, std::vector<DecodedSegment>& decided) {
  if (emission.size() != static_cast<std::size_t>(nodes_)) throw Error("internal error: emissions of the wrong size");
  const std::int64_t t = frames_;
  newly_decided_count_ = 0;
  std::copy(emission.begin(), emission.end(), emissions_.begin() + (t % ring_frames_) * nodes_);
  // The recursion of viterbi() in hmm_algorithms.cpp, the same comparisons in the same order, so
  // that with an unbounded lag the decided path is the offline one exactly.
  if (t == 0) {
    std::fill(next_score_.begin(), next_score_.end(), kLogZero);
    for (int j = 0; j < nodes_; ++j) came_by(0, j) = -1;
    for (std::size_t k = 0; k < graph_.initial_arcs.size(); ++k) {
      const GraphArc& arc = graph_.initial_arcs[k];
      if (arc.log_prob > next_score_[static_cast<std::size_t>(arc.to)]) {
        next_score_[static_cast<std::size_t>(arc.to)] = arc.log_prob;
        came_by(0, arc.to) = -1 - static_cast<int>(k);
      }
    }
    for (int j = 0; j < nodes_; ++j) next_score_[static_cast<std::size_t>(j)] += emission[static_cast<std::size_t>(j)];
  } else {
    for (int j = 0; j < nodes_; ++j) {
      double best = kLogZero;
      int best_arc = -1;
      for (int a : graph_.incoming(j)) {
        const GraphArc& arc = graph_.arcs[static_cast<std::size_t>(a)];
        const double candidate = score_[static_cast<std::size_t>(arc.from)] + arc.log_prob;
        if (candidate > best) {
          best = candidate;
          best_arc = a;
        }
      }
      next_score_[static_cast<std::size_t>(j)] =
          best == kLogZero ? kLogZero : best + emission[static_cast<std::size_t>(j)];
      came_by(t, j) = best_arc;
    }
  }
  score_.swap(next_score_);
  ++frames_;

  frontier_.clear();
  for (int j = 0; j < nodes_; ++j)
    if (score_[static_cast<std::size_t>(j)] > kLogZero) frontier_.push_back(j);
  if (frontier_.empty()) throw Error(fmt::format("no path of the phone loop reaches frame {}", t));

  // Where do all surviving paths meet? Follow them back together until they are one.
  std::int64_t frame = t;
  while (frontier_.size() > 1 && frame > decided_) {
    ++stamp_;
    next_frontier_.clear();
    for (int node : frontier_) {
      const int from = predecessor(frame, node);
      if (mark_[static_cast<std::size_t>(from)] != stamp_) {
        mark_[static_cast<std::size_t>(from)] = stamp_;
        next_frontier_.push_back(from);
      }
    }
    frontier_.swap(next_frontier_);
    --frame;
  }
  if (frontier_.size() == 1) {
    decide(frame, frontier_.front(), decided);
    return;
  }
  if (frames_ - decided_ <= max_lag_) return;

  // Out of time: the best path so far decides the oldest undecided frame, and the paths that do
  // not pass through its node there are dropped, so that no later decision contradicts it.
  ++forced_;
  const auto best = static_cast<int>(std::max_element(score_.begin(), score_.end()) - score_.begin());
  const std::int64_t forced_frame = frames_ - 1 - max_lag_;
  const int forced_node = ancestor(best, forced_frame);
  for (int j = 0; j < nodes_; ++j)
    if (score_[static_cast<std::size_t>(j)] > kLogZero && ancestor(j, forced_frame) != forced_node)
      score_[static_cast<std::size_t>(j)] = kLogZero;
  decide(forced_frame, forced_node, decided);
}

void StreamingViterbi::best_path(std::int64_t last, std::vector<int>& nodes) {
  nodes.clear();
  if (last < decided_ || last >= frames_) return;
  const auto best = static_cast<int>(std::max_element(score_.begin(), score_.end()) - score_.begin());
  int node = ancestor(best, last);
  nodes.resize(static_cast<std::size_t>(last - decided_ + 1));
  for (std::int64_t t = last; t >= decided_; --t) {
    nodes[static_cast<std::size_t>(t - decided_)] = node;
    if (t > 0) node = predecessor(t, node);
  }
}

void StreamingViterbi::finish(std::vector<DecodedSegment>& decided) {
  newly_decided_count_ = 0;
  if (frames_ == 0) return;
  double best = kLogZero;
  int node = -1;
  for (const GraphArc& arc : graph_.final_arcs) {
    const double candidate = score_[static_cast<std::size_t>(arc.from)] + arc.log_prob;
    if (candidate > best) {
      best = candidate;
      node = arc.from;
    }
  }
  if (node < 0) node = static_cast<int>(std::max_element(score_.begin(), score_.end()) - score_.begin());
  if (decided_ < frames_) decide(frames_ - 1, node, decided);
  if (open_)
    decided.push_back(DecodedSegment{graph_.segments[static_cast<std::size_t>(open_segment_)],
                                     static_cast<int>(open_first_frame_), static_cast<int>(frames_)});
  open_ = false;
}

void ScoreCheckOptions::validate() const {
  AlignOptions limits;
  limits.max_score_deviations = max_score_deviations;
  limits.validate();
  if (window_frames < 1 || window_frames > 30000)
    throw UsageError(fmt::format("the score check's window must be 1 to 30000 frames, not {}", window_frames));
}

void StreamingRecognizerOptions::validate() const {
  loop.validate();
  mean.validate();
  score_check.validate();
  if (max_lag_frames < 1 || max_lag_frames > 30000)
    throw UsageError(fmt::format("the maximum lag must be 1 to 30000 frames, not {}", max_lag_frames));
  if (digital_gap_frames < 0 || digital_gap_frames > 30000)
    throw UsageError(fmt::format("the digital silence gap must be 0 to 30000 frames, not {}", digital_gap_frames));
}

Eigen::VectorXd silence_cepstra(const AcousticModel& model, int dimensions) {
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(dimensions);
  const std::vector<int>& states = model.hmms[phonetics::kSilence].states;
  for (int s : states) {
    const DiagonalGmm& g = model.states[static_cast<std::size_t>(s)];
    mean += (g.means.leftCols(dimensions).transpose() * g.weights) / static_cast<double>(states.size());
  }
  return mean;
}

namespace {

const StreamingRecognizerOptions& validated(const StreamingRecognizerOptions& options) {
  options.validate();
  return options;
}

int cepstral_dimensions(const audio::MfccOptions& features) {
  return features.num_ceps + (features.target_kind.has(audio::kZerothCepstrum) ? 1 : 0);
}

}  // namespace

StreamingRecognizer::StreamingRecognizer(const AcousticModel& model, const audio::MfccOptions& features,
                                         const StreamingRecognizerOptions& options)
    : scorer_(model),
      graph_(build_phone_loop(model, validated(options).loop)),
      features_(features, options.mean,
                silence_cepstra(model, std::min<int>(cepstral_dimensions(features), static_cast<int>(model.dim())))),
      emissions_(scorer_, graph_),
      viterbi_(graph_, options.max_lag_frames),
      frame_shift_(features.target_rate * 1e-7),
      max_lag_frames_(options.max_lag_frames),
      row_(static_cast<std::size_t>(features.dimension())),
      node_log_likelihood_(static_cast<std::size_t>(graph_.node_count())),
      missing_data_(node_log_likelihood_.size(), 0.0),
      silence_only_(node_log_likelihood_.size(), kLogZero),
      digital_gap_frames_(options.digital_gap_frames),
      frame_no_evidence_(static_cast<std::size_t>(options.max_lag_frames) + 2, 0),
      // A model without training scores (none aligned) gives nothing to judge against.
      score_check_enabled_(options.score_check.enabled && model.scores.count > 0),
      score_mean_(model.scores.mean),
      score_threshold_(score_check_enabled_ ? align::score_threshold(model, options.score_check.max_score_deviations)
                                            : kLogZero),
      window_(static_cast<std::size_t>(options.score_check.window_frames), 0.0),
      lowest_margin_(std::numeric_limits<double>::infinity()) {
  if (features.dimension() != model.dim())
    throw Error(
        fmt::format("the features have {} dimensions, the aligner model {}", features.dimension(), model.dim()));
  const std::vector<int>& silence_states = model.hmms[phonetics::kSilence].states;
  for (std::size_t n = 0; n < silence_only_.size(); ++n)
    if (std::find(silence_states.begin(), silence_states.end(), graph_.nodes[n].state) != silence_states.end())
      silence_only_[n] = 0.0;
  decided_.reserve(64);
  best_path_.reserve(static_cast<std::size_t>(options.max_lag_frames) + 2);
}

double StreamingRecognizer::window_threshold() const {
  if (window_count_ == 0) return kLogZero;
  const double widening = std::sqrt(static_cast<double>(window_.size()) / static_cast<double>(window_count_));
  return score_mean_ - (score_mean_ - score_threshold_) * widening;
}

double StreamingRecognizer::window_score() const {
  return window_count_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                            : window_sum_ / static_cast<double>(window_count_);
}

void StreamingRecognizer::check_scores() {
  if (!score_check_enabled_) return;
  const std::span<const double> scores = viterbi_.newly_decided_log_likelihoods();
  const std::int64_t first = viterbi_.decided_frames() - static_cast<std::int64_t>(scores.size());
  bool added = false;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (frame_no_evidence_[static_cast<std::size_t>((first + static_cast<std::int64_t>(i)) %
                                                    static_cast<std::int64_t>(frame_no_evidence_.size()))])
      continue;  // no evidence: as offline scores leave digital silence out
    if (window_count_ == window_.size())
      window_sum_ -= window_[window_next_];
    else
      ++window_count_;
    window_[window_next_] = scores[i];
    window_sum_ += scores[i];
    window_next_ = (window_next_ + 1) % window_.size();
    added = true;
  }
  if (!added || window_count_ * 8 < window_.size()) return;
  const double margin = window_score() - window_threshold();
  lowest_margin_ = std::min(lowest_margin_, margin);
  refusing_ = margin < 0.0;
}

void StreamingRecognizer::take_decided(std::vector<LivePhone>& phones, double decided_at, bool at_end) {
  // As offline recognition reads its path (to_alignment in aligner.cpp): a phone from its first
  // frame's start to its last frame's end, neighbouring silences merged. A silence is held until
  // the phone after it is known not to be one.
  // While the score check refuses, every phone decided is written as SIL.
  for (const DecodedSegment& segment : decided_) {
    phonetics::PhoneInterval phone{segment.segment.phone, segment.first_frame * frame_shift_,
                                   segment.end_frame * frame_shift_};
    const bool refused = refusing_ && phone.phone != phonetics::kSilence;
    if (refused) phone.phone = phonetics::kSilence;
    // Only a silence (or a phone refused while it was under way) starts before what is written.
    if (phone.start < silence_written_until_) {
      phone.start = silence_written_until_;  // its first part is written already
      // Nothing is left of it, unless it is the last, which runs on to the end of the audio.
      if (phone.end <= phone.start && !(at_end && &segment == &decided_.back())) continue;
    }
    if (pending_ && pending_phone_.phone == phonetics::kSilence && phone.phone == phonetics::kSilence) {
      pending_phone_.end = phone.end;
      pending_refused_ = pending_refused_ || refused;
      continue;
    }
    if (pending_) phones.push_back(LivePhone{pending_phone_, decided_at, at_end, pending_refused_});
    pending_ = true;
    pending_phone_ = phone;
    pending_refused_ = refused;
  }
  decided_.clear();
  const Segment* next = viterbi_.open_segment();
  const bool next_refused = next != nullptr && next->phone != phonetics::kSilence && refusing_;
  const bool silence_under_way = next != nullptr && (next->phone == phonetics::kSilence || next_refused);
  if (pending_ && (pending_phone_.phone != phonetics::kSilence || (next != nullptr && !silence_under_way))) {
    phones.push_back(LivePhone{pending_phone_, decided_at, at_end, pending_refused_});
    pending_ = false;
  }
  // A silence under way (with the decided one before it, if any) is written as far as it is
  // decided once that is max_lag_frames long.
  if (!silence_under_way) return;
  const double start = pending_ ? pending_phone_.start
                                : std::max(silence_written_until_, viterbi_.open_segment_first_frame() * frame_shift_);
  const double decided_end = static_cast<double>(viterbi_.decided_frames()) * frame_shift_;
  if (decided_end - start < max_lag_frames_ * frame_shift_ - 1e-9) return;
  phones.push_back(LivePhone{phonetics::PhoneInterval{phonetics::kSilence, start, decided_end}, decided_at, at_end,
                             (pending_ && pending_refused_) || next_refused});
  pending_ = false;
  silence_written_until_ = decided_end;
}

void StreamingRecognizer::decided_unwritten(std::vector<phonetics::PhoneInterval>& out) const {
  out.clear();
  if (pending_) out.push_back(pending_phone_);
  const Segment* open = viterbi_.open_segment();
  if (open == nullptr) return;
  const double start =
      std::max(silence_written_until_, static_cast<double>(viterbi_.open_segment_first_frame()) * frame_shift_);
  const double end = decided_seconds();
  if (!(end > start)) return;
  const phonetics::PhoneId phone = refusing_ ? phonetics::kSilence : open->phone;
  if (!out.empty() && out.back().phone == phonetics::kSilence && phone == phonetics::kSilence)
    out.back().end = end;
  else
    out.push_back(phonetics::PhoneInterval{phone, start, end});
}

void StreamingRecognizer::likely_unwritten(int hold_frames, std::vector<phonetics::PhoneInterval>& out) {
  decided_unwritten(out);
  viterbi_.best_path(viterbi_.frames() - 1 - hold_frames, best_path_);
  std::int64_t frame = viterbi_.decided_frames();
  for (const int node : best_path_) {
    const phonetics::PhoneId said =
        graph_.segments[static_cast<std::size_t>(graph_.nodes[static_cast<std::size_t>(node)].segment)].phone;
    const phonetics::PhoneId phone = refusing_ ? phonetics::kSilence : said;
    const double start = static_cast<double>(frame) * frame_shift_, end = static_cast<double>(++frame) * frame_shift_;
    if (!out.empty() && out.back().phone == phone && out.back().end == start)
      out.back().end = end;
    else
      out.push_back(phonetics::PhoneInterval{phone, start, end});
  }
}

void StreamingRecognizer::decode_ready_frames(std::vector<LivePhone>& phones) {
  while (features_.next(row_)) {
    // Digital silence, and the frames whose window its edge cuts (their sudden onset or cut-off
    // looks like a stop's burst to the model: offline `recognize` takes it for one), carry no
    // evidence about what is said.
    const bool no_evidence = features_.released_near_digital_silence();
    frame_no_evidence_[static_cast<std::size_t>(viterbi_.frames() %
                                                static_cast<std::int64_t>(frame_no_evidence_.size()))] = no_evidence;
    if (!no_evidence) {
      heard_sound_ = true;
      digital_run_ = 0;
      emissions_.score(row_, node_log_likelihood_);
    } else {
      // Before any sound nothing has been said yet: silence. Later, offline knows whether sound
      // follows (then the zeros are between sounds: no evidence) or not (silence after the last
      // sound); a stream does not. A short run is taken for a gap inside speech (a closure), so
      // no evidence, the transitions decide; once longer than any such gap it is a pause or a
      // muted microphone, silence, so that the phone before it ends and the pause is written.
      if (features_.released_digital_silence()) ++digital_silence_frames_;
      ++digital_run_;
      const std::vector<double>& scores =
          heard_sound_ && digital_run_ <= digital_gap_frames_ ? missing_data_ : silence_only_;
      std::copy(scores.begin(), scores.end(), node_log_likelihood_.begin());
    }
    viterbi_.step(node_log_likelihood_, decided_);
    check_scores();
    take_decided(phones, static_cast<double>(features_.samples_needed()) / sample_rate(), false);
  }
}

void StreamingRecognizer::push(std::span<const float> samples, std::vector<LivePhone>& phones) {
  features_.push(samples);
  decode_ready_frames(phones);
}

void StreamingRecognizer::finish(std::vector<LivePhone>& phones) {
  features_.end_of_input();
  decode_ready_frames(phones);
  viterbi_.finish(decided_);
  check_scores();
  const double duration = audio_seconds();
  take_decided(phones, duration, true);
  if (pending_) phones.push_back(LivePhone{pending_phone_, duration, true, pending_refused_});
  pending_ = false;
  // The last phone runs to the end of the audio, as offline.
  if (!phones.empty() && phones.back().at_end) phones.back().phone.end = std::max(phones.back().phone.end, duration);
}

}  // namespace lipmotion::align
