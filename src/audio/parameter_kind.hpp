// HTK's parameter kind (HTK Book §5.10): a base kind (MFCC, FBANK ...) and qualifier bits, named
// like "MFCC_0_D_A" and stored as a 16-bit code in parameter file headers.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace lipmotion::audio {

enum class HtkBaseKind : std::uint16_t {
  waveform = 0,
  lpc = 1,
  lpc_reflection = 2,
  lpc_cepstra = 3,
  lpc_delta_cepstra = 4,
  reflection = 5,
  mfcc = 6,
  fbank = 7,
  melspec = 8,
  user = 9,
  discrete = 10,
  plp = 11,
  anon = 12,
};

// Qualifier bits, HTK's octal values written in decimal.
enum HtkQualifier : std::uint16_t {
  kEnergy = 64,             // _E log energy
  kNoAbsoluteEnergy = 128,  // _N
  kDelta = 256,             // _D
  kAcceleration = 512,      // _A
  kCompressed = 1024,       // _C
  kZeroMean = 2048,         // _Z cepstral mean subtracted
  kChecksum = 4096,         // _K CRC appended
  kZerothCepstrum = 8192,   // _0 C0
};

struct ParameterKind {
  HtkBaseKind base = HtkBaseKind::mfcc;
  std::uint16_t qualifiers = kZerothCepstrum;

  bool has(HtkQualifier q) const { return (qualifiers & q) != 0; }
  std::uint16_t code() const { return static_cast<std::uint16_t>(static_cast<std::uint16_t>(base) | qualifiers); }

  // "MFCC_0_D_A" (case-insensitive); UsageError for an unknown base or qualifier.
  static ParameterKind parse(std::string_view text);
  // From a header's code; Error for an unknown base kind.
  static ParameterKind from_code(std::uint16_t code);
  std::string to_string() const;

  friend bool operator==(const ParameterKind&, const ParameterKind&) = default;
};

}  // namespace lipmotion::audio
