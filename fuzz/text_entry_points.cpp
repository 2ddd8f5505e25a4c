// The text formats of the phonetics stage: tracks and the four alignment formats.
#include "fuzz/fuzz_support.hpp"

#include "phonetics/label_io.hpp"
#include "track/track_io.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_track(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".track.csv");
  parse_or_clean_error(file, [&] { track::read_track(file, std::nullopt); });
  parse_or_clean_error(file, [&] { track::read_track(file, FrameRate{25, 1}); });
}

namespace {

void fuzz_alignment(std::span<const std::uint8_t> input, std::string_view extension) {
  const fs::path file = input_file(input, extension);
  parse_or_clean_error(file, [&] { phonetics::read_alignment(file); });
}

}  // namespace

void fuzz_lab(std::span<const std::uint8_t> input) { fuzz_alignment(input, ".lab"); }
void fuzz_textgrid(std::span<const std::uint8_t> input) { fuzz_alignment(input, ".TextGrid"); }
void fuzz_alignment_json(std::span<const std::uint8_t> input) { fuzz_alignment(input, ".json"); }
void fuzz_grid_align(std::span<const std::uint8_t> input) { fuzz_alignment(input, ".align"); }

}  // namespace lipmotion::fuzz
