// Word boundaries from the sentence HMM's posteriors instead of its single best path: the
// forward-backward pass over the forced sentence graph gives, for every word, the probability
// that it starts (ends) at each frame boundary; the boundary is put at that distribution's median,
// which uses every path's evidence where the Viterbi path commits to one (cf. posterior-based
// segmentation in Toledano et al., IEEE TSAP 2003).
#pragma once

#include <cstddef>
#include <vector>

#include "align/emissions.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"
#include "phonetics/alignment.hpp"

namespace lipmotion::align {

// Per word of the graph: the probability of each frame boundary t (0..T; t = the first frame of
// the word for a start, one past its last frame for an end).
struct WordBoundaryPosteriors {
  std::vector<std::vector<double>> starts;  // words x (T + 1)
  std::vector<std::vector<double>> ends;
};

// `word_count` words (Segment::word 0..word_count-1), each passed exactly once by every path.
// Empty vectors when no path fits the frames.
WordBoundaryPosteriors word_boundary_posteriors(const HmmGraph& graph, const Emissions& emissions, int word_count,
                                                ForwardBackwardWorkspace& workspace);

// The median frame boundary of a distribution over 0..T: the first t whose cumulative mass
// reaches one half.
int median_boundary(const std::vector<double>& distribution);

// Moves every word boundary of `alignment` (times on the frame grid of `frame_shift`) to the
// median of its posterior, keeping every phone and pause at least one frame long; the words
// follow their phones. A boundary shared by a word's end and the next word's start takes the
// start's posterior (the same distribution when nothing can come between them).
void move_to_posterior_medians(phonetics::Alignment& alignment, const WordBoundaryPosteriors& posteriors,
                               double frame_shift);

}  // namespace lipmotion::align
