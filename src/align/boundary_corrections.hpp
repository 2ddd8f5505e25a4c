// Boundary-specific corrections of HMM word boundaries (Toledano, Hernández Gómez and Villarrubia,
// "Automatic phonetic segmentation", IEEE Trans. Speech Audio Process. 11(6), 2003): a forced
// aligner places the boundary between two given phones with a consistent bias against the
// convention of reference alignments (where a stop's closure goes, how much of a vowel-to-vowel
// transition belongs to each word, whether the breath before the first word is part of it). That
// bias is learnt per phone pair as the median of (reference - aligned) over the training
// utterances, and added to the aligned boundaries of new speech. A pair of words met often enough
// has a correction of its own, which takes the phone pair's place: in a small vocabulary the same
// phones can meet with different conventions (GRID's "seven soon" against "one soon").
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "phonetics/alignment.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::align {

struct BoundaryCorrectionOptions {
  // A phone pair needs this many reference boundaries for a correction of its own.
  std::size_t min_count = 2;
  // A pair of words needs this many reference boundaries for a correction of its own (0: no word
  // pair corrections); the word pair's count includes both the end and the start it joins.
  std::size_t word_pair_min_count = 10;
  // Corrections larger than this are capped: a larger median means the aligner and the
  // references disagree about more than a convention.
  double max_shift = 0.1;  // seconds
  void validate() const;
};

struct BoundaryShift {
  double seconds = 0.0;   // added to an aligned boundary between the pair's phones
  std::size_t count = 0;  // reference boundaries it was learnt from
};

// The phones on either side of a word boundary in an alignment: SIL where the word meets a pause
// or the edge of the utterance.
using PhonePair = std::pair<phonetics::PhoneId, phonetics::PhoneId>;
// The words on either side of a word boundary, lower case: empty where there is none (a pause or
// the utterance's edge).
using WordPair = std::pair<std::string, std::string>;

// A word boundary of an alignment: where phone `phone` of Alignment::phones starts, which word
// starts there and which ends there (-1: none, e.g. beside a pause or the utterance's edge).
struct WordBoundary {
  std::size_t phone = 0;
  int starting_word = -1;
  int ending_word = -1;
  PhonePair pair;
  double time = 0.0;
};

// The word boundaries of `alignment` in time order, each with its phone pair and time. Error when
// a word does not start on one of its phones.
std::vector<WordBoundary> word_boundaries(const phonetics::Alignment& alignment);
// The words that meet at `boundary` of `alignment`.
WordPair word_pair_at(const phonetics::Alignment& alignment, const WordBoundary& boundary);

// Moves every word boundary of `alignment`, in time order, to `target(boundary)` rounded to the
// frame grid, keeping every phone (and any pause) at least one frame long and the whole file
// covered; the words follow their phones. Error when a word does not start on one of its phones.
void move_word_boundaries(phonetics::Alignment& alignment, double frame_shift,
                          const std::function<double(const WordBoundary&)>& target);

class BoundaryCorrections {
 public:
  // From training utterances aligned by the model (`aligned`) and their reference alignments
  // (`references`, same order; only the word times are used). Utterances whose words differ from
  // their reference's are skipped. Shifts are rounded to whole frames of `frame_shift` seconds.
  static BoundaryCorrections learn(std::span<const phonetics::Alignment> aligned,
                                   std::span<const phonetics::Alignment> references, double frame_shift,
                                   const BoundaryCorrectionOptions& options = {});

  bool empty() const { return shifts_.empty() && word_pair_shifts_.empty(); }
  const std::map<PhonePair, BoundaryShift>& shifts() const { return shifts_; }
  const std::map<WordPair, BoundaryShift>& word_pair_shifts() const { return word_pair_shifts_; }
  void set(PhonePair pair, BoundaryShift shift);  // Error unless the shift is finite
  void set(WordPair pair, BoundaryShift shift);   // the words lower-cased; Error unless finite

  // The shift of a boundary: its word pair's when it has one, else its phone pair's, else 0.
  double shift_at(const phonetics::Alignment& alignment, const WordBoundary& boundary) const;

  // Moves every word boundary of `alignment` by its shift_at(), keeping every phone (and any
  // pause) at least one frame long and the whole file covered; the words follow their phones.
  void apply(phonetics::Alignment& alignment, double frame_shift) const;

 private:
  std::map<PhonePair, BoundaryShift> shifts_;
  std::map<WordPair, BoundaryShift> word_pair_shifts_;
};

}  // namespace lipmotion::align
