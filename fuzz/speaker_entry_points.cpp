// The landmark and eye files of a speaker's work cache (work/landmarks/ID.landmarks,
// work/eyes/ID.eyes.json), which a resumed build reads back instead of running dlib's predictor
// again.
#include <cmath>

#include "fuzz/fuzz_support.hpp"

#include "core/error.hpp"
#include "core/limits.hpp"
#include "speaker/eye_cache.hpp"
#include "speaker/landmark_cache.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_landmarks(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".landmarks");
  std::optional<speaker::ClipLandmarks> landmarks;
  parse_or_clean_error(file, [&] { landmarks = speaker::read_landmarks(file); });
  if (!landmarks) return;
  // What a build writes back must read back the same, point for point (the cache's promise).
  const fs::path saved = scratch_folder() / "saved.landmarks";
  speaker::write_landmarks(saved, *landmarks);
  speaker::ClipLandmarks again;
  try {
    again = speaker::read_landmarks(saved);
  } catch (const std::exception& e) {
    throw Violation("landmarks that read and write do not read again: " + shorten(describe(e)));
  }
  if (again.size() != landmarks->size()) throw Violation("landmarks written and read back have another frame count");
  for (std::size_t f = 0; f < again.size(); ++f)
    if (again[f].has_value() != (*landmarks)[f].has_value() || (again[f] && *again[f] != *(*landmarks)[f]))
      throw Violation("landmarks written and read back differ at frame " + std::to_string(f));
}

void fuzz_eyes(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".eyes.json");
  std::optional<face::ClipEyes> eyes;
  parse_or_clean_error(file, [&] { eyes = speaker::read_eyes(file); });
  if (!eyes) return;
  // Written back and read again: the same frame rate, ratios and frames, bit for bit.
  const fs::path saved = scratch_folder() / "saved.eyes.json";
  speaker::write_eyes(saved, *eyes);
  face::ClipEyes again;
  try {
    again = speaker::read_eyes(saved);
  } catch (const std::exception& e) {
    throw Violation("eyes that read and write do not read again: " + shorten(describe(e)));
  }
  if (!(again.fps == eyes->fps) || again.ratios.size() != eyes->ratios.size() ||
      again.closed_and_open.size() != eyes->closed_and_open.size() || again.blinks.size() != eyes->blinks.size())
    throw Violation("eyes written and read back differ in rate or counts");
  for (std::size_t t = 0; t < again.ratios.size(); ++t)
    if (std::isnan(again.ratios[t]) != std::isnan(eyes->ratios[t]) ||
        (!std::isnan(again.ratios[t]) && again.ratios[t] != eyes->ratios[t]))
      throw Violation("eyes written and read back differ at frame " + std::to_string(t));
}

}  // namespace lipmotion::fuzz
