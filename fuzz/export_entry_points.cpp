// The mouth calibration beside a face model (FACE.mouth.json), which the exports read.
#include "fuzz/fuzz_support.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "export/mouth_calibration.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_face_mouth(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".mouth.json");
  std::optional<exports::MouthCalibration> calibration;
  parse_or_clean_error(file, [&] { calibration = exports::MouthCalibration::load(file); });
  if (!calibration) return;
  // Every measure placed in its range, as the exports do for each frame: always within [0, 1].
  for (std::size_t m = 0; m < exports::MouthMeasures::kCount; ++m)
    for (const double value : {-1e300, -1.0, 0.0, 0.5, 1.0, 1e300}) {
      const exports::MeasureRange& r = calibration->ranges[m];
      for (const double v : {value, r.p5, r.p50, r.p95}) {
        const double placed[] = {calibration->scaled(m, v), calibration->above_median(m, v),
                                 calibration->below_median(m, v)};
        for (const double p : placed)
          if (!(p >= 0.0 && p <= 1.0)) throw Violation("a calibration that loads places a measure outside [0, 1]");
      }
    }
  const fs::path saved = scratch_folder() / "saved.mouth.json";
  calibration->save(saved);
  try {
    exports::MouthCalibration::load(saved);
  } catch (const std::exception& e) {
    throw Violation("a mouth calibration that loads and saves does not load again: " + shorten(describe(e)));
  }
}

}  // namespace lipmotion::fuzz
