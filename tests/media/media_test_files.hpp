// Test inputs made on the spot: hand-written PCM wav files, files made by the ffmpeg CLI, and
// damaged copies of the embedded clips.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace lipmotion::testing {

// A 16-bit PCM wav file; `interleaved` holds channels x frames samples. `declared_frames`
// (when not negative) is written into the header instead of the true count.
void write_pcm_wav(const std::filesystem::path& path, int sample_rate, int channels,
                   const std::vector<std::int16_t>& interleaved, long declared_frames = -1);

// Runs the ffmpeg CLI quietly with `arguments` (output last); true when it succeeded.
bool run_ffmpeg(const std::string& arguments);

// Converts `source` to `target` with the ffmpeg CLI, `options` between input and output; true
// when it succeeded.
bool transcode(const std::filesystem::path& source, const std::string& options, const std::filesystem::path& target);

// The first `bytes` bytes of `source`.
void write_prefix(const std::filesystem::path& source, const std::filesystem::path& target, std::size_t bytes);
// The first `fraction` of the bytes of `source`: a file cut short, as by an interrupted copy.
void write_cut(const std::filesystem::path& source, const std::filesystem::path& target, double fraction);

// The first frame of `video` as FFmpeg's own tools show it (rotation applied), packed RGB24,
// decoded by the ffmpeg CLI through the file `raw`; empty when ffmpeg failed.
std::string ffmpeg_first_frame(const std::filesystem::path& video, const std::filesystem::path& raw);

void write_bytes(const std::filesystem::path& path, const std::string& bytes);
std::string random_bytes(std::size_t count, unsigned seed);

// The message of the lipmotion::Error that `action` must throw naming `path` (a test failure when
// it throws nothing, or names another file).
std::string error_about(const std::filesystem::path& path, const std::function<void()>& action);

}  // namespace lipmotion::testing
