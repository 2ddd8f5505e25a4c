#include "audio/parameter_kind.hpp"

#include <array>
#include <utility>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::audio {
namespace {

constexpr std::array<std::string_view, 13> kBaseNames = {"WAVEFORM", "LPC",  "LPREFC", "LPCEPSTRA", "LPDELCEP",
                                                         "IREFC",    "MFCC", "FBANK",  "MELSPEC",   "USER",
                                                         "DISCRETE", "PLP",  "ANON"};

// In HTK's order of the suffixes.
constexpr std::array<std::pair<char, HtkQualifier>, 8> kQualifierLetters = {{{'E', kEnergy},
                                                                             {'N', kNoAbsoluteEnergy},
                                                                             {'D', kDelta},
                                                                             {'A', kAcceleration},
                                                                             {'C', kCompressed},
                                                                             {'Z', kZeroMean},
                                                                             {'K', kChecksum},
                                                                             {'0', kZerothCepstrum}}};

constexpr std::uint16_t kBaseMask = 077;
constexpr std::uint16_t kKnownQualifiers = 64 | 128 | 256 | 512 | 1024 | 2048 | 4096 | 8192;

}  // namespace

ParameterKind ParameterKind::parse(std::string_view text) {
  const std::string upper = to_upper(trim(text));
  const std::vector<std::string_view> parts = split(upper, '_');
  ParameterKind kind;
  kind.qualifiers = 0;
  bool found = false;
  for (std::size_t i = 0; i < kBaseNames.size(); ++i) {
    if (parts[0] == kBaseNames[i]) {
      kind.base = static_cast<HtkBaseKind>(i);
      found = true;
    }
  }
  if (!found) throw UsageError("unknown HTK parameter kind '" + shorten(text) + "' (expected e.g. MFCC_0_D_A)");
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string_view part = parts[i];
    bool known = false;
    for (const auto& [letter, bit] : kQualifierLetters) {
      if (part.size() == 1 && part[0] == letter) {
        kind.qualifiers |= bit;
        known = true;
      }
    }
    if (!known) {
      throw UsageError("unknown qualifier _" + shorten(part) + " in HTK parameter kind '" + shorten(text) +
                       "' (known: _E _N _D _A _C _Z _K _0)");
    }
  }
  return kind;
}

ParameterKind ParameterKind::from_code(std::uint16_t code) {
  const std::uint16_t base = code & kBaseMask;
  if (base >= kBaseNames.size()) throw Error("unknown HTK parameter kind code " + std::to_string(code));
  if ((code & ~kBaseMask & ~kKnownQualifiers) != 0) {
    throw Error("unsupported qualifiers in HTK parameter kind code " + std::to_string(code));
  }
  return ParameterKind{static_cast<HtkBaseKind>(base), static_cast<std::uint16_t>(code & ~kBaseMask)};
}

std::string ParameterKind::to_string() const {
  std::string name(kBaseNames[static_cast<std::size_t>(base)]);
  for (const auto& [letter, bit] : kQualifierLetters) {
    if (has(bit)) {
      name += '_';
      name += letter;
    }
  }
  return name;
}

}  // namespace lipmotion::audio
