// Writes MP4 (or any container FFmpeg muxes, by the file's extension) with H.264 video from RGB24
// frames (libx264 through libavcodec) and, optionally, one mono audio track (AAC, or MP2 where
// the AAC encoder is missing). The file appears only when finish() succeeds: until then it is a
// temporary file in the same folder, removed if the writer is destroyed unfinished.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"

namespace lipmotion::media {

struct VideoWriterOptions {
  int crf = 18;                     // x264 constant rate factor: lower is better (0 = lossless)
  std::string preset = "veryfast";  // x264 speed preset
  void validate() const;
};

class VideoWriter {
 public:
  // Frames are width x height RGB24; H.264 in 4:2:0 needs even sizes, so an odd last column or
  // row is dropped.
  VideoWriter(const std::filesystem::path& path, int width, int height, FrameRate fps,
              const VideoWriterOptions& options = {});
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Mono samples in 16-bit integer units (as decode_audio gives them), muxed beside the video.
  // Call before the first frame. The audio plays for as long as it lasts, whatever the video's length.
  void set_audio(std::vector<float> samples, int sample_rate);
  // One frame of width * height * 3 bytes, rows `stride` bytes apart.
  void write_frame(const std::uint8_t* rgb, std::ptrdiff_t stride);
  // Flushes the encoders, writes the trailer and renames the file into place.
  void finish();
  std::int64_t frames_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lipmotion::media
