// Private to src/media: an opened media file with a decoder on its best stream of one type.
// Shared by the audio and video decoders so that both report missing, unreadable, stream-less and
// corrupt files the same way.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

namespace lipmotion::media::detail {

struct FormatContextDeleter {
  void operator()(AVFormatContext* context) const { avformat_close_input(&context); }
};
struct CodecContextDeleter {
  void operator()(AVCodecContext* context) const { avcodec_free_context(&context); }
};
struct PacketDeleter {
  void operator()(AVPacket* packet) const { av_packet_free(&packet); }
};
struct FrameDeleter {
  void operator()(AVFrame* frame) const { av_frame_free(&frame); }
};
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;

FramePtr allocate_frame();

// FFmpeg's text for an AVERROR code.
std::string ffmpeg_error_text(int code);

class StreamDecoder {
 public:
  // What a decoder does with damaged data: report it as an Error, or conceal it (the frame is
  // still produced, with decode_error_flags set) as FFmpeg's tools do.
  enum class Damage { report, conceal };

  // Opens `path` and the decoder of its best stream of `type` (audio or video). Throws
  // lipmotion::Error naming the file when it is missing, unreadable by FFmpeg or has no such stream.
  StreamDecoder(const std::filesystem::path& path, AVMediaType type, Damage damage);

  // Decodes the next frame into `frame`; false at the end of the stream. A packet the file ends
  // in the middle of is an Error, and so is damaged data when the decoder reports damage.
  bool receive(AVFrame* frame);

  const std::filesystem::path& path() const { return path_; }
  AVFormatContext* format() const { return format_.get(); }
  AVStream* stream() const { return format_->streams[stream_index_]; }
  AVCodecContext* codec() const { return codec_.get(); }
  // A timestamp of this stream in seconds from the start of the file (the container's start time).
  double seconds_from_start(std::int64_t timestamp) const;
  // The stream's duration as the container declares it, in seconds; negative when unknown.
  double declared_duration() const;
  // True when the declared duration is the stream's own, false when it is the container's (the
  // end of its longest stream).
  bool declares_stream_duration() const { return stream()->duration != AV_NOPTS_VALUE; }
  // Samples the demuxer told the decoder to discard so far, in the packets' skip-samples side data:
  // at the start (encoder delay) and at the end (padding of the last frame).
  std::int64_t start_samples_discarded() const { return start_discarded_; }
  std::int64_t end_samples_discarded() const { return end_discarded_; }

 private:
  [[noreturn]] void throw_corrupt(int status) const;
  void count_discarded_samples(const AVPacket& packet);

  std::filesystem::path path_;
  std::unique_ptr<AVFormatContext, FormatContextDeleter> format_;
  std::unique_ptr<AVCodecContext, CodecContextDeleter> codec_;
  std::unique_ptr<AVPacket, PacketDeleter> packet_;
  int stream_index_ = -1;
  bool input_finished_ = false;
  std::int64_t start_discarded_ = 0;
  std::int64_t end_discarded_ = 0;
};

}  // namespace lipmotion::media::detail
