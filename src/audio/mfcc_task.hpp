// The work behind `lipmotion mfcc`: decode, analyse, write HTK or CSV, for one file or many.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "audio/mfcc_options.hpp"

namespace lipmotion::audio {

struct MfccTaskOptions {
  std::vector<std::filesystem::path> inputs;  // media files (any FFmpeg reads)
  // One input: the output file (.mfc/.htk: HTK parameter file; .csv). Several: a folder that
  // receives STEM.FORMAT for each input.
  std::filesystem::path output;
  std::string format = "mfc";                                  // for several inputs: mfc, htk or csv
  std::filesystem::path config;                                // HTK config file (optional), read first
  std::vector<std::pair<std::string, std::string>> variables;  // HTK variables set after it, in order
  std::optional<int> sample_rate;                              // Hz, set last (overrides SOURCERATE)

  // UsageError for no inputs, an unknown output format, repeated stems, or an output that is
  // an input (the config file included).
  void validate() const;
  // The output path for input `index`.
  std::filesystem::path output_for(std::size_t index) const;
};

// The analysis options: defaults, then the config file, the variables, the sample rate; validated.
MfccOptions resolve_mfcc_options(const MfccTaskOptions& task);

// Writes the MFCC of every input, atomically, several files in parallel. Error naming the file at
// the first failure; outputs finished before it stay, none is left half-written.
void run_mfcc_task(const MfccTaskOptions& task);

}  // namespace lipmotion::audio
