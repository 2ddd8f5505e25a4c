// A time alignment of words and phones to audio (docs/FORMATS.md, "Alignments"). Times are seconds.
#pragma once

#include <algorithm>
#include <cmath>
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
  // How far the sound fell below free phone recognition when aligned to the transcript, per
  // frame, over the whole file and over its worst stretch, beside the aligner's limits for each
  // (it refuses above them; the local limit infinite when it has no local check). When an aligner
  // with those checks made the alignment.
  struct TranscriptFit {
    double mismatch = 0.0, mismatch_limit = 0.0;
    double local_mismatch = 0.0, local_mismatch_limit = 0.0;
    // The larger of the two figures as a fraction of its limit: above 1 is refused.
    double share_of_limit() const {
      const double whole = mismatch / mismatch_limit;
      return std::isfinite(local_mismatch_limit) ? std::max(whole, local_mismatch / local_mismatch_limit) : whole;
    }
  };
  std::optional<TranscriptFit> transcript_fit;
};

}  // namespace lipmotion::phonetics
