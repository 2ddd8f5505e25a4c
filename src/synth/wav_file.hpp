// 16-bit PCM mono WAV (RIFF) files, written by libsndfile: what `say` writes and what FFmpeg,
// Praat and every game engine read.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <span>

namespace lipmotion::synth {

// The whole file: 44-byte RIFF/WAVE header (PCM, mono, 16 bit, little-endian) and the samples.
// Error when the data would not fit a RIFF chunk (over 4 GiB).
void write_wav(std::ostream& out, std::span<const std::int16_t> samples, int sample_rate);

}  // namespace lipmotion::synth
