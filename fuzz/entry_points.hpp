// The fuzzed entry points: one per parser, each taking arbitrary bytes through the parser's public
// reader exactly as the CLI calls it, and checking what the CLI promises about bad input: an Error
// whose one-line message names the file and stays short, or a result that is usable (a model that
// loads can be used and saved and then read back). A broken promise throws Violation; crashes,
// hangs and memory errors are left for the sanitizers and libFuzzer to see.
// The libFuzzer programs (fuzz/fuzz_target.cpp) and the suite's replay of kept inputs
// (tests/fuzz/replay_test.cpp) call the same functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion::fuzz {

struct Violation : std::logic_error {
  using std::logic_error::logic_error;
};

// The entry points, each in the file of the stage it fuzzes (text_, audio_, dynamics_, face_,
// align_, export_, speaker_ and survey_entry_points.cpp), so that a fuzz program links only that
// stage.
void fuzz_track(std::span<const std::uint8_t> input);
void fuzz_lab(std::span<const std::uint8_t> input);
void fuzz_textgrid(std::span<const std::uint8_t> input);
void fuzz_alignment_json(std::span<const std::uint8_t> input);
void fuzz_grid_align(std::span<const std::uint8_t> input);
void fuzz_htk_features(std::span<const std::uint8_t> input);
void fuzz_htk_config(std::span<const std::uint8_t> input);
void fuzz_dynamics_model(std::span<const std::uint8_t> input);
void fuzz_face_model(std::span<const std::uint8_t> input);
void fuzz_aligner_model(std::span<const std::uint8_t> input);
void fuzz_stream(std::span<const std::uint8_t> input);
void fuzz_head_motion(std::span<const std::uint8_t> input);
void fuzz_blinks(std::span<const std::uint8_t> input);
void fuzz_face_mouth(std::span<const std::uint8_t> input);
void fuzz_landmarks(std::span<const std::uint8_t> input);
void fuzz_eyes(std::span<const std::uint8_t> input);
void fuzz_survey_request(std::span<const std::uint8_t> input);

using EntryPoint = void (*)(std::span<const std::uint8_t> input);

struct Target {
  std::string_view name;  // also the folder of its seeds and kept inputs
  EntryPoint run;
};

// Every target, by name (entry_points.cpp, which links every stage).
std::span<const Target> targets();
const Target* find_target(std::string_view name);

}  // namespace lipmotion::fuzz
