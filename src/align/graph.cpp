#include "align/graph.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "core/error.hpp"

namespace lipmotion::align {

int HmmGraph::minimum_frames() const {
  // Breadth-first over arcs: every arc into a node takes one frame.
  std::vector<int> frames(nodes.size(), std::numeric_limits<int>::max());
  std::deque<int> queue;
  for (const GraphArc& arc : initial_arcs) {
    if (frames[arc.to] != 1) {
      frames[arc.to] = 1;
      queue.push_back(arc.to);
    }
  }
  while (!queue.empty()) {
    const int node = queue.front();
    queue.pop_front();
    for (int a : outgoing(node)) {
      const int next = arcs[a].to;
      if (frames[next] > frames[node] + 1) {
        frames[next] = frames[node] + 1;
        queue.push_back(next);
      }
    }
  }
  int best = std::numeric_limits<int>::max();
  for (const GraphArc& arc : final_arcs) best = std::min(best, frames[arc.from]);
  return best == std::numeric_limits<int>::max() ? 0 : best;
}

int GraphBuilder::add_node(RawNode node) {
  raw_.push_back(std::move(node));
  return static_cast<int>(raw_.size()) - 1;
}

int GraphBuilder::add_junction() { return add_node(RawNode{}); }

void GraphBuilder::add_arc(int from, int to, double log_prob, int transition) {
  raw_[from].out.push_back(RawArc{to, log_prob, transition});
}

void GraphBuilder::add_skip(int from, int to, double log_prob) { add_arc(from, to, log_prob, -1); }

void GraphBuilder::add_hmm(int from, int to, int hmm_index, int word) {
  const PhoneHmm& hmm = model_.hmm(hmm_index);
  const int S = hmm.emitting();
  // One segment per phone: the whole HMM for a phone or sp, each phone's states for a word HMM.
  const int first_segment = static_cast<int>(segments_.size());
  std::vector<int> segment_of_state(S, first_segment);
  if (hmm_index < kHmmCount) {
    segments_.push_back(
        Segment{hmm_index, word,
                hmm_index == kShortPauseHmm ? phonetics::kSilence : static_cast<phonetics::PhoneId>(hmm_index)});
  } else {
    const WordHmm& word_hmm = model_.word_hmms[hmm_index - kHmmCount];
    for (int s = 0; s < S; ++s) {
      if (s % word_hmm.states_per_phone == 0) segments_.push_back(Segment{hmm_index, word, word_hmm.phone_of_state(s)});
      segment_of_state[s] = static_cast<int>(segments_.size()) - 1;
    }
  }
  // HTK numbering: 0 = `from`, 1..S = new emitting nodes, S+1 = `to`.
  std::vector<int> node_of(S + 2);
  node_of[0] = from;
  node_of[S + 1] = to;
  for (int s = 1; s <= S; ++s) {
    RawNode node;
    node.emitting = true;
    node.state = hmm.states[s - 1];
    node.segment = segment_of_state[s - 1];
    node_of[s] = add_node(std::move(node));
  }
  for (int i = 0; i <= S; ++i) {
    for (int j = 1; j <= S + 1; ++j) {
      const double p = hmm.transitions(i, j);
      if (p <= 0.0) continue;
      raw_transitions_.push_back(TransitionRef{static_cast<std::int16_t>(hmm_index), static_cast<std::int8_t>(i),
                                               static_cast<std::int8_t>(j)});
      add_arc(node_of[i], node_of[j], std::log(p), static_cast<int>(raw_transitions_.size()) - 1);
    }
  }
}

HmmGraph GraphBuilder::compile(int final_junction) const {
  HmmGraph graph;
  graph.segments = segments_;
  std::vector<int> compiled(raw_.size(), -1);
  std::vector<int> sources{0};
  for (std::size_t i = 0; i < raw_.size(); ++i) {
    if (!raw_[i].emitting) continue;
    compiled[i] = graph.node_count();
    graph.nodes.push_back(GraphNode{raw_[i].state, raw_[i].segment});
    sources.push_back(static_cast<int>(i));
  }

  // Every path from a source through junctions to an emitting node (or the end) becomes an arc.
  struct Pending {
    int raw;
    double log_prob;
    std::size_t transitions;  // how many of `chain` belong to this path
    bool crossed_junction;
  };
  std::vector<int> chain;
  for (int source : sources) {
    const bool from_start = !raw_[source].emitting;
    std::vector<std::pair<Pending, std::size_t>> stack;  // (state, index of next arc to try)
    stack.push_back({Pending{source, 0.0, 0, from_start}, 0});
    chain.clear();
    while (!stack.empty()) {
      auto& [here, next_arc] = stack.back();
      const RawNode& node = raw_[here.raw];
      if (next_arc == node.out.size()) {
        stack.pop_back();
        continue;
      }
      const RawArc& raw_arc = node.out[next_arc++];
      chain.resize(here.transitions);
      if (raw_arc.transition >= 0) chain.push_back(raw_arc.transition);
      const double log_prob = here.log_prob + raw_arc.log_prob;
      const RawNode& target = raw_[raw_arc.to];
      const bool crossed = here.crossed_junction || !target.emitting;
      if (target.emitting || raw_arc.to == final_junction) {
        GraphArc arc;
        arc.from = from_start ? GraphArc::kStart : compiled[source];
        arc.to = target.emitting ? compiled[raw_arc.to] : GraphArc::kFinal;
        arc.log_prob = log_prob;
        arc.first_transition = static_cast<int>(graph.transitions.size());
        arc.transition_count = static_cast<int>(chain.size());
        // A new phone starts past a junction, or inside a word HMM where its states change phone.
        arc.enters_segment = here.crossed_junction || (target.emitting && target.segment != raw_[source].segment);
        for (int t : chain) graph.transitions.push_back(raw_transitions_[t]);
        if (!target.emitting) {
          if (!from_start) graph.final_arcs.push_back(arc);
        } else if (from_start) {
          graph.initial_arcs.push_back(arc);
        } else {
          graph.arcs.push_back(arc);
        }
        continue;
      }
      if (stack.size() > raw_.size()) throw Error("internal error: the HMM graph has a cycle that takes no frames");
      stack.push_back({Pending{raw_arc.to, log_prob, chain.size(), crossed}, 0});
    }
  }

  // CSR indices by destination and by source.
  const int N = graph.node_count();
  graph.in_offsets.assign(N + 1, 0);
  graph.out_offsets.assign(N + 1, 0);
  for (const GraphArc& arc : graph.arcs) {
    ++graph.in_offsets[arc.to + 1];
    ++graph.out_offsets[arc.from + 1];
  }
  for (int n = 0; n < N; ++n) {
    graph.in_offsets[n + 1] += graph.in_offsets[n];
    graph.out_offsets[n + 1] += graph.out_offsets[n];
  }
  graph.arcs_by_destination.resize(graph.arcs.size());
  graph.arcs_by_source.resize(graph.arcs.size());
  std::vector<int> in_fill(graph.in_offsets.begin(), graph.in_offsets.end() - 1);
  std::vector<int> out_fill(graph.out_offsets.begin(), graph.out_offsets.end() - 1);
  for (std::size_t a = 0; a < graph.arcs.size(); ++a) {
    graph.arcs_by_destination[in_fill[graph.arcs[a].to]++] = static_cast<int>(a);
    graph.arcs_by_source[out_fill[graph.arcs[a].from]++] = static_cast<int>(a);
  }
  return graph;
}

HmmGraph build_sentence_graph(const AcousticModel& model,
                              std::span<const std::vector<std::vector<phonetics::PhoneId>>> words,
                              const SentenceGraphOptions& options) {
  GraphBuilder builder(model);
  const auto edge_silence = [&](int from) {
    const int to = builder.add_junction();
    builder.add_hmm(from, to, phonetics::kSilence, -1);
    if (options.optional_edge_silence) builder.add_skip(from, to);
    return to;
  };
  int junction = edge_silence(builder.start());
  for (std::size_t w = 0; w < words.size(); ++w) {
    const int word_end = builder.add_junction();
    std::vector<std::vector<phonetics::PhoneId>> variants;
    for (const auto& variant : words[w]) {
      if (variant.empty()) throw Error("internal error: empty pronunciation");
      if (std::find(variants.begin(), variants.end(), variant) == variants.end()) variants.push_back(variant);
    }
    for (const auto& variant : variants) {
      const int word_hmm = options.word_hmms ? model.find_word_hmm(variant) : -1;
      if (word_hmm >= 0) {
        builder.add_hmm(junction, word_end, word_hmm, static_cast<int>(w));
        continue;
      }
      int here = junction;
      for (std::size_t p = 0; p < variant.size(); ++p) {
        const int next = p + 1 == variant.size() ? word_end : builder.add_junction();
        builder.add_hmm(here, next, variant[p], static_cast<int>(w));
        here = next;
      }
    }
    junction = word_end;
    if (w + 1 == words.size()) break;
    const int next_word = builder.add_junction();
    if (options.short_pause_between_words)
      builder.add_hmm(junction, next_word, kShortPauseHmm, -1);  // its tee transition skips it
    else
      builder.add_skip(junction, next_word);
    if (options.silence_between_words) builder.add_hmm(junction, next_word, phonetics::kSilence, -1);
    junction = next_word;
  }
  return builder.compile(edge_silence(junction));
}

void PhoneLoopOptions::validate() const {
  if (!std::isfinite(language_model_scale) || language_model_scale < 0.0 || language_model_scale > 100.0)
    throw UsageError("language model scale must be between 0 and 100");
  if (!std::isfinite(phone_insertion_log_penalty) || std::abs(phone_insertion_log_penalty) > 1000.0)
    throw UsageError("phone insertion penalty must be between -1000 and 1000");
}

HmmGraph build_phone_loop(const AcousticModel& model, const PhoneLoopOptions& options) {
  options.validate();
  GraphBuilder builder(model);
  const Eigen::MatrixXd& bigram = model.phone_bigram;
  std::vector<int> phones, entry(phonetics::kPhoneCount, -1), exit(phonetics::kPhoneCount, -1);
  for (int q = 0; q < static_cast<int>(phonetics::kPhoneCount); ++q) {
    if (!std::isfinite(bigram.col(q).maxCoeff())) continue;  // never seen in training
    phones.push_back(q);
    entry[q] = builder.add_junction();
    exit[q] = builder.add_junction();
    builder.add_hmm(entry[q], exit[q], q, -1);
  }
  if (phones.empty()) throw Error("the aligner model's phone bigram allows no phone");
  const int final_junction = builder.add_junction();
  const auto weight = [&](int previous, int next) { return options.language_model_scale * bigram(previous, next); };
  for (int q : phones) {
    if (std::isfinite(bigram(kSentenceBoundary, q)))
      builder.add_skip(builder.start(), entry[q], weight(kSentenceBoundary, q) + options.phone_insertion_log_penalty);
    for (int p : phones)
      if (std::isfinite(bigram(p, q)))
        builder.add_skip(exit[p], entry[q], weight(p, q) + options.phone_insertion_log_penalty);
    if (std::isfinite(bigram(q, kSentenceBoundary)))
      builder.add_skip(exit[q], final_junction, weight(q, kSentenceBoundary));
  }
  return builder.compile(final_junction);
}

}  // namespace lipmotion::align
