// The work behind `lipmotion phones` and `lipmotion labels`: options (with their checks) and the
// calls that do it, so that the CLI only binds options.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion {

struct PhonesOptions {
  std::string text;
  std::filesystem::path dictionary;             // default_cmudict_path() when empty
  std::vector<std::filesystem::path> lexicons;  // --lexicon: extra words, in order
  PronunciationGuesser guess;                   // for words in no lexicon; none: they are an error
  void validate() const;                        // UsageError when the text has no words
};

// One line per word and pronunciation variant, "word<TAB>PH ON ES", words in text order. Error
// listing every unknown word when there is no guesser.
std::string list_pronunciations(const PhonesOptions& options);

struct LabelsOptions {
  std::filesystem::path input;        // .json, .lab, .TextGrid or .align
  std::filesystem::path output;       // .json, .lab, .TextGrid, or *.track.csv / *.frames.csv
  std::optional<FrameRate> fps;       // required for frame outputs
  std::optional<std::size_t> frames;  // default: the frames that start within the duration
  bool frame_output() const;          // output is *.track.csv or *.frames.csv
  void validate() const;              // UsageError for unknown formats, missing/misplaced options
};

// Converts the alignment, or writes its per-frame voted labels as a track with no feature
// columns (`# fps=F`, `# alignment=INPUT`, `frame,t,phone`). Atomic; never over the input.
void convert_labels(const LabelsOptions& options);

}  // namespace lipmotion
