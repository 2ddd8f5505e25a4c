// The state graph that alignment, recognition and training run over: a sentence's phone HMMs
// unrolled in order (pronunciation variants as alternative paths, optional silences), or a phone
// loop. Built with non-emitting junctions, then compiled so that only emitting states remain:
// every path through junctions becomes one arc that remembers the HMM transitions it used
// (for re-estimation) and whether it starts a new phone (for reading the path back).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "align/acoustic_model.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::align {

// One HMM transition, (hmm, from, to) in HTK state numbering.
struct TransitionRef {
  std::int16_t hmm = 0;
  std::int8_t from = 0;
  std::int8_t to = 0;
};

// One phone instance of the graph: what a run of its states is written as. A word HMM has one
// segment per phone.
struct Segment {
  int hmm = 0;    // phone index, kShortPauseHmm, or a word HMM (AcousticModel::hmm)
  int word = -1;  // index of the word it belongs to; -1 for silences
  phonetics::PhoneId phone = phonetics::kSilence;
};

struct GraphNode {
  int state = 0;    // index into AcousticModel::states
  int segment = 0;  // index into HmmGraph::segments
};

// An arc between emitting nodes. `from` == kStart for arcs out of the sentence start, `to` ==
// kFinal for arcs into its end.
struct GraphArc {
  static constexpr int kStart = -1;
  static constexpr int kFinal = -1;
  int from = 0;
  int to = 0;
  double log_prob = 0.0;
  int first_transition = 0;  // range in HmmGraph::transitions
  int transition_count = 0;
  bool enters_segment = false;  // passes through a junction: a new phone starts at `to`
};

class HmmGraph {
 public:
  std::vector<GraphNode> nodes;
  std::vector<Segment> segments;
  std::vector<GraphArc> arcs;              // between emitting nodes
  std::vector<GraphArc> initial_arcs;      // from kStart
  std::vector<GraphArc> final_arcs;        // to kFinal
  std::vector<TransitionRef> transitions;  // the HMM transitions each arc used, by range
  // Arcs by destination (for the forward pass) and by source (backward), as CSR offsets into
  // `arcs_by_destination` / `arcs_by_source` (indices into `arcs`).
  std::vector<int> in_offsets, arcs_by_destination;
  std::vector<int> out_offsets, arcs_by_source;

  int node_count() const { return static_cast<int>(nodes.size()); }
  std::span<const int> incoming(int node) const {
    return {arcs_by_destination.data() + in_offsets[node],
            static_cast<std::size_t>(in_offsets[node + 1] - in_offsets[node])};
  }
  std::span<const int> outgoing(int node) const {
    return {arcs_by_source.data() + out_offsets[node],
            static_cast<std::size_t>(out_offsets[node + 1] - out_offsets[node])};
  }
  std::span<const TransitionRef> transitions_of(const GraphArc& arc) const {
    return {transitions.data() + arc.first_transition, static_cast<std::size_t>(arc.transition_count)};
  }
  // The fewest frames any path from start to end takes (0 if there is no path).
  int minimum_frames() const;
};

// Builds graphs from phone HMMs joined at junctions (non-emitting nodes), then compiles them.
class GraphBuilder {
 public:
  explicit GraphBuilder(const AcousticModel& model) : model_(model) {}
  int start() const { return 0; }
  int add_junction();
  // The HMM `hmm` (AcousticModel::hmm: a phone, sp or a word HMM) from junction `from` to junction
  // `to`, for word `word`. Junctions must not form a cycle through skips (tee models included):
  // every loop has to take a frame.
  void add_hmm(int from, int to, int hmm, int word);
  // A path from junction `from` to junction `to` that takes no frames.
  void add_skip(int from, int to, double log_prob = 0.0);
  // Compiles with `final_junction` as the end of every complete path.
  HmmGraph compile(int final_junction) const;

 private:
  struct RawArc {
    int to;
    double log_prob;
    int transition;  // index into raw_transitions_, or -1
  };
  struct RawNode {
    bool emitting = false;
    int state = -1;
    int segment = -1;
    std::vector<RawArc> out;
  };
  int add_node(RawNode node);
  void add_arc(int from, int to, double log_prob, int transition);

  const AcousticModel& model_;
  std::vector<RawNode> raw_{RawNode{}};  // node 0: the start junction
  std::vector<TransitionRef> raw_transitions_;
  std::vector<Segment> segments_;
};

// What may come between words and around the sentence.
struct SentenceGraphOptions {
  bool short_pause_between_words = true;  // HTK's tee model sp after every word but the last
  bool silence_between_words = true;      // a full SIL as another alternative between words
  bool optional_edge_silence = true;      // SIL at the start and end may be skipped
  // A pronunciation that has a word HMM in the model is built from it instead of its phones.
  bool word_hmms = true;
  bool operator==(const SentenceGraphOptions&) const = default;
};

// The sentence HMM: words in order, each as any of its pronunciation variants.
HmmGraph build_sentence_graph(const AcousticModel& model,
                              std::span<const std::vector<std::vector<phonetics::PhoneId>>> words,
                              const SentenceGraphOptions& options = {});

struct PhoneLoopOptions {
  double language_model_scale = 1.0;         // weight of the phone bigram's log probabilities
  double phone_insertion_log_penalty = 0.0;  // added each time a phone is entered
  void validate() const;
};

// Any sequence of the phones that the bigram allows, weighted by the bigram (phone recognition).
HmmGraph build_phone_loop(const AcousticModel& model, const PhoneLoopOptions& options = {});

}  // namespace lipmotion::align
