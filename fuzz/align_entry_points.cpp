// The aligner's acoustic model (.hmm).
#include "fuzz/fuzz_support.hpp"

#include <optional>

#include "align/acoustic_model.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_aligner_model(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(with_checksum(input), ".hmm");
  std::optional<align::AcousticModel> model;
  parse_or_clean_error(file, [&] { model = align::AcousticModel::load(file); });
  if (!model) return;
  const fs::path saved = scratch_folder() / "saved.hmm";
  model->save(saved);
  try {
    align::AcousticModel::load(saved);
  } catch (const std::exception& e) {
    throw Violation("an aligner model that loads and saves does not load again: " + shorten(describe(e)));
  }
}

}  // namespace lipmotion::fuzz
