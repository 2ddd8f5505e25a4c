// The alignment formats behind label_io.hpp, one file each, and the checks they share.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>

#include "phonetics/alignment.hpp"

namespace lipmotion::phonetics::label_formats {

// Times are compared with a tolerance far below any format's resolution (HTK's is 100 ns), so
// that a boundary written in one unit and read in another still meets its neighbour.
inline constexpr double kTimeTolerance = 1e-9;
// Later times than this (about 115 days) are taken for corrupt files, not recordings.
inline constexpr double kLatestTime = 1e7;

// Whether the phone lies within the word's interval (up to kTimeTolerance).
inline bool phone_within(const PhoneInterval& phone, const WordInterval& word) {
  return phone.start >= word.start - kTimeTolerance && phone.end <= word.end + kTimeTolerance;
}

// Checks one tier's intervals as they are read, in order. `where` names the place for the error
// ("line 12", "phones[3]"); errors name the file.
class IntervalChecker {
 public:
  explicit IntervalChecker(const std::filesystem::path& file) : file_(file) {}
  void check(double start, double end, const std::string& where);
  double last_end() const { return last_end_; }

 private:
  const std::filesystem::path& file_;
  double last_end_ = 0.0;
};

// Sets the duration to the end of the last interval when it is not given, checks that it is not
// shorter than the intervals, and that there is something in the alignment at all.
void finish(Alignment& alignment, const std::filesystem::path& file);

// Word labels that stand for silence, not a spoken word: "", sil, sp, <eps>, !ENTER, !EXIT,
// <s>, </s> (any case).
bool is_silence_word(std::string_view word);

Alignment read_json(std::string_view text, const std::filesystem::path& file);
void write_json(std::ostream& out, const Alignment& alignment);

Alignment read_htk_lab(std::string_view text, const std::filesystem::path& file);
void write_htk_lab(std::ostream& out, const Alignment& alignment);

Alignment read_textgrid(std::string_view text, const std::filesystem::path& file);
void write_textgrid(std::ostream& out, const Alignment& alignment);

Alignment read_grid_align(std::string_view text, const std::filesystem::path& file);

}  // namespace lipmotion::phonetics::label_formats
