#include "synth/wav_file.hpp"

#include <array>
#include <bit>
#include <limits>
#include <ostream>

#include "core/error.hpp"

namespace lipmotion::synth {
namespace {

void put_u32(std::ostream& out, std::uint32_t value) {
  const std::array<char, 4> bytes{static_cast<char>(value & 0xFF), static_cast<char>((value >> 8) & 0xFF),
                                  static_cast<char>((value >> 16) & 0xFF), static_cast<char>((value >> 24) & 0xFF)};
  out.write(bytes.data(), bytes.size());
}

void put_u16(std::ostream& out, std::uint16_t value) {
  const std::array<char, 2> bytes{static_cast<char>(value & 0xFF), static_cast<char>((value >> 8) & 0xFF)};
  out.write(bytes.data(), bytes.size());
}

}  // namespace

void write_wav(std::ostream& out, std::span<const std::int16_t> samples, int sample_rate) {
  constexpr std::uint16_t kChannels = 1;
  constexpr std::uint16_t kBitsPerSample = 16;
  constexpr std::uint16_t kBlockAlign = kChannels * kBitsPerSample / 8;
  constexpr std::uint64_t kHeaderAfterSize = 36;  // RIFF size counts from "WAVE" to the end
  const std::uint64_t data_bytes = static_cast<std::uint64_t>(samples.size()) * kBlockAlign;
  if (data_bytes + kHeaderAfterSize > std::numeric_limits<std::uint32_t>::max())
    throw Error("the speech is too long for a WAV file (over 4 GiB of samples)");
  out.write("RIFF", 4);
  put_u32(out, static_cast<std::uint32_t>(data_bytes + kHeaderAfterSize));
  out.write("WAVEfmt ", 8);
  put_u32(out, 16);  // size of the PCM format chunk
  put_u16(out, 1);   // PCM
  put_u16(out, kChannels);
  put_u32(out, static_cast<std::uint32_t>(sample_rate));
  put_u32(out, static_cast<std::uint32_t>(sample_rate) * kBlockAlign);
  put_u16(out, kBlockAlign);
  put_u16(out, kBitsPerSample);
  out.write("data", 4);
  put_u32(out, static_cast<std::uint32_t>(data_bytes));
  // The samples are little-endian on disk, as on every machine lipmotion builds for.
  static_assert(std::endian::native == std::endian::little, "WAV samples are written as the machine stores them");
  out.write(reinterpret_cast<const char*>(samples.data()), static_cast<std::streamsize>(data_bytes));
}

}  // namespace lipmotion::synth
