#include "phonetics/tasks.hpp"

#include <algorithm>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/label_io.hpp"
#include "phonetics/lexicon.hpp"
#include "phonetics/track_io.hpp"

namespace lipmotion {
namespace {
constexpr std::size_t kMaxFrames = 100'000'000;  // over 11 days at 100 fps: anything more is a typo
}

void PhonesOptions::validate() const {
  if (normalize_words(text).empty()) throw UsageError("no words in the text '" + shorten(text) + "'");
}

std::string list_pronunciations(const PhonesOptions& options) {
  options.validate();
  Lexicon lexicon = Lexicon::load(options.dictionary.empty() ? default_cmudict_path() : options.dictionary);
  for (const auto& file : options.lexicons) lexicon.add_file(file);
  const std::vector<std::string> words = normalize_words(options.text);
  if (options.guess) add_guesses(lexicon, words, options.guess);
  const auto pronunciations = pronounce(lexicon, words);
  std::string listing;
  for (std::size_t i = 0; i < words.size(); ++i)
    for (const Pronunciation& variant : pronunciations[i])
      listing += words[i] + "\t" + format_pronunciation(variant) + "\n";
  return listing;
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
  const auto format = alignment_format_for(output);
  if (!format || !can_write(*format))
    throw UsageError("unknown output format (expected .json, .lab, .TextGrid, .track.csv or .frames.csv)", output);
  if (fps || frames) throw UsageError("--fps and --frames apply only to .track.csv and .frames.csv outputs", output);
}

void convert_labels(const LabelsOptions& options) {
  options.validate();
  ensure_not_an_input(options.output, {options.input});
  const Alignment alignment = read_alignment(options.input);
  if (!options.frame_output()) {
    write_alignment(options.output, alignment);
    return;
  }
  const std::size_t frames = options.frames ? *options.frames : frame_count_for(alignment.duration, *options.fps);
  if (frames > kMaxFrames)
    throw Error("the alignment lasts " + std::to_string(alignment.duration) + " s: too long to label frame by frame",
                options.input);
  Track track;
  track.fps = *options.fps;
  track.phones = label_frames(alignment.phones, track.fps, frames);
  track.features.resize(static_cast<Eigen::Index>(track.phones.size()), 0);
  track.metadata.emplace_back("alignment", options.input.filename().string());
  write_track(options.output, track);
  const auto unlabelled = std::count(track.phones.begin(), track.phones.end(), kNoPhone);
  if (unlabelled > 0)
    warn("{}: {} of {} frames lie outside every phone interval and are labelled '-'{}", options.output.string(),
         unlabelled, track.phones.size(),
         alignment_format_for(options.input) == AlignmentFormat::grid_align
             ? " (GRID .align files have no phones, only words)"
             : "");
}

}  // namespace lipmotion
