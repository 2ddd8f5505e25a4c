// Audio from any file FFmpeg reads (GRID's MPEG-1 MP2 track, wav, flac, mp4, mkv ...), as one
// mono channel at the analysis rate.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

namespace lipmotion::media {

struct AudioClip {
  // Mono samples in 16-bit integer units: each is the whole number in [-32768, 32767] that a
  // 16-bit PCM file of this audio would hold, stored as float. HTK reads 16-bit integers, so the
  // MFCC defined on these values is HTK's whatever the file's own sample format.
  std::vector<float> samples;
  int sample_rate = 16000;     // of `samples`
  int source_sample_rate = 0;  // of the file's stream
  int source_channels = 0;     // averaged into the one channel
  double start_time = 0.0;     // seconds from the file's start to the first sample

  std::size_t size() const { return samples.size(); }
  double duration() const { return static_cast<double>(samples.size()) / sample_rate; }
};

// Decodes the best audio stream of `path`, downmixes all channels to their mean and resamples to
// `sample_rate` with libswresample. Throws lipmotion::Error naming the file when it is missing,
// not readable by FFmpeg, has no audio stream, holds no samples, or is truncated or corrupt.
AudioClip decode_audio(const std::filesystem::path& path, int sample_rate = 16000);

// The sample rate of the best audio stream of `path`, as its codec declares it (errors as
// decode_audio's).
int audio_sample_rate(const std::filesystem::path& path);

}  // namespace lipmotion::media
