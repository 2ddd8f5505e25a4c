// The landmark files of a speaker's work cache (work/landmarks/ID.landmarks), which a resumed
// build reads back instead of running dlib's predictor again.
#include "fuzz/fuzz_support.hpp"

#include "core/error.hpp"
#include "core/limits.hpp"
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

}  // namespace lipmotion::fuzz
