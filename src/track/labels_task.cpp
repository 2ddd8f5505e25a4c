#include "track/labels_task.hpp"

#include <algorithm>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/label_io.hpp"
#include "track/track_io.hpp"

namespace lipmotion::track {
namespace {
constexpr std::size_t kMaxFrames = 100'000'000;  // over 11 days at 100 fps: anything more is a typo
}

bool LabelsOptions::frame_output() const {
  const std::string name = output.filename().string();
  return name.ends_with(".track.csv") || name.ends_with(".frames.csv");
}

void LabelsOptions::validate() const {
  if (input.empty()) throw UsageError("no input alignment given");
  if (output.empty()) throw UsageError("no output given (-o FILE)");
  if (frame_output()) {
    if (!fps) throw UsageError("--fps is required to label frames", output);
    if (frames && (*frames == 0 || *frames > kMaxFrames))
      throw UsageError("--frames must be between 1 and " + std::to_string(kMaxFrames), output);
    return;
  }
  const auto format = phonetics::alignment_format_for(output);
  if (!format || !phonetics::can_write(*format))
    throw UsageError("unknown output format (expected .json, .lab, .TextGrid, .track.csv or .frames.csv)", output);
  if (fps || frames) throw UsageError("--fps and --frames apply only to .track.csv and .frames.csv outputs", output);
}

void convert_labels(const LabelsOptions& options) {
  options.validate();
  ensure_not_an_input(options.output, {options.input});
  const phonetics::Alignment alignment = phonetics::read_alignment(options.input);
  if (!options.frame_output()) {
    phonetics::write_alignment(options.output, alignment);
    return;
  }
  const std::size_t frames =
      options.frames ? *options.frames : phonetics::frame_count_for(alignment.duration, *options.fps);
  if (frames > kMaxFrames)
    throw Error("the alignment lasts " + std::to_string(alignment.duration) + " s: too long to label frame by frame",
                options.input);
  Track track;
  track.fps = *options.fps;
  track.phones = phonetics::label_frames(alignment.phones, track.fps, frames);
  track.features.resize(static_cast<Eigen::Index>(track.phones.size()), 0);
  track.metadata.emplace_back("alignment", options.input.filename().string());
  write_track(options.output, track);
  const auto unlabelled = std::count(track.phones.begin(), track.phones.end(), phonetics::kNoPhone);
  if (unlabelled > 0)
    warn("{}: {} of {} frames lie outside every phone interval and are labelled '-'{}", options.output.string(),
         unlabelled, track.phones.size(),
         phonetics::alignment_format_for(options.input) == phonetics::AlignmentFormat::grid_align
             ? " (GRID .align files have no phones, only words)"
             : "");
}

}  // namespace lipmotion::track
