// HTK parameter files and configurations.
#include "fuzz/fuzz_support.hpp"

#include "audio/htk_file.hpp"
#include "audio/mfcc_options.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_htk_features(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".mfc");
  parse_or_clean_error(file, [&] { audio::read_htk_parameters(file); });
}

void fuzz_htk_config(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".cfg");
  parse_or_clean_error(file, [&] {
    audio::MfccOptions options;
    audio::read_htk_config(file, options);
  });
}

}  // namespace lipmotion::fuzz
