// A time alignment of words and phones to audio (docs/FORMATS.md, "Alignments"). Times are seconds.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "phonetics/phone_set.hpp"

namespace lipmotion::phonetics {

struct PhoneInterval {
  PhoneId phone = kSilence;
  double start = 0.0;
  double end = 0.0;
};

struct WordInterval {
  std::string word;
  double start = 0.0;
  double end = 0.0;
  std::vector<PhoneInterval> phones;
};

struct Alignment {
  std::string audio;                  // the media file it was made from, if known
  double duration = 0.0;              // of the audio, seconds
  std::vector<WordInterval> words;    // spoken words only, in order
  std::vector<PhoneInterval> phones;  // the whole file without gaps, silences included
  // Average acoustic log-likelihood per frame, when an aligner made it (to spot bad alignments).
  std::optional<double> score;
};

}  // namespace lipmotion::phonetics
