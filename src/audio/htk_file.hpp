// HTK parameter files (HTK Book §5.10.1): a 12-byte big-endian header (nSamples int32,
// sampPeriod int32 in 100 ns, sampSize int16 bytes per frame, parmKind int16), then the frames as
// big-endian float32. Reading also accepts compressed (_C: int16 with scale and offset) and
// checksummed (_K) files as HTK writes them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>

#include "audio/mfcc.hpp"
#include "audio/parameter_kind.hpp"

namespace lipmotion::audio {

struct HtkParameters {
  ParameterKind kind;
  std::int32_t sample_period = 100000;  // 100 ns units
  FeatureMatrix features;               // frames x values per frame
};

// Uncompressed, without checksum (the _C and _K bits of `kind` must be clear).
void write_htk_parameters(std::ostream& out, const HtkParameters& parameters);
void write_htk_parameters(const std::filesystem::path& path, const HtkParameters& parameters);  // atomic

// Error naming the file for a short, inconsistent or truncated file.
HtkParameters read_htk_parameters(const std::filesystem::path& path);

}  // namespace lipmotion::audio
