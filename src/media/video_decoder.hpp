// Video frames from any file FFmpeg reads, one at a time, as packed RGB24, upright (the stream's
// rotation applied) and at the stream's exact (rational) frame rate even when its frames come at
// variable times.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "core/frame_rate.hpp"

namespace lipmotion::media {

struct VideoFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3 bytes, rows top to bottom, no padding
  std::int64_t index = 0;         // counts frames at the decoder's frame_rate() from 0
  double time = 0.0;              // the first frame's time in the file (seconds) + index / frame_rate()
  bool damaged = false;           // the decoder concealed damaged data in this frame

  const std::uint8_t* pixel(int x, int y) const {
    return rgb.data() +
           (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  }
};

class VideoDecoder {
 public:
  // Opens the best video stream of `path`. Throws lipmotion::Error naming the file when it is
  // missing, not readable by FFmpeg, has no video stream, or no usable frame rate.
  explicit VideoDecoder(const std::filesystem::path& path);
  ~VideoDecoder();
  VideoDecoder(VideoDecoder&&) noexcept;
  VideoDecoder& operator=(VideoDecoder&&) noexcept;

  const std::filesystem::path& path() const;
  // The stream's nominal rate as FFmpeg guesses it (av_guess_frame_rate: its base rate, or its
  // average when the base rate is implausibly high), else its average.
  FrameRate frame_rate() const;
  // Of the frames as delivered: upright, so a phone's portrait video stored landscape with a
  // quarter-turn display matrix is taller than wide.
  int width() const;
  int height() const;
  // The container's frame count, or duration x frame rate when it has none.
  std::int64_t frame_count_estimate() const;
  double duration() const;  // seconds, as the container declares it (negative if unknown)

  // Decodes the next frame into `frame`, reusing its buffer; false after the last frame. Frames
  // are resampled by timestamp to frame_rate(): frame k is the latest decoded frame whose
  // timestamp rounds to k / frame_rate() from the first frame's, or earlier, so a variable-rate
  // recording repeats a frame over a gap and drops one of two frames close together, and frame k
  // still shows time k / frame_rate(). A constant-rate stream delivers every frame once. Damaged
  // frames are concealed (FFmpeg's error concealment) and marked. Throws Error for unreadable
  // data, when the file ends in the middle of the last frame (a cut file), and when the stream
  // ends before its first frame.
  bool next_frame(VideoFrame& frame);
  // Frames so far whose damage the decoder concealed.
  std::int64_t damaged_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Every frame of the file's video stream (each with its own buffer).
std::vector<VideoFrame> read_video_frames(const std::filesystem::path& path);

}  // namespace lipmotion::media
