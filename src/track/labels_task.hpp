// The work behind `lipmotion labels`: converting an alignment between formats, or labelling its
// frames as a track with no feature columns. Options (with their checks) and the call that does
// it, so that the CLI only binds options.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>

#include "core/frame_rate.hpp"

namespace lipmotion::track {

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

}  // namespace lipmotion::track
