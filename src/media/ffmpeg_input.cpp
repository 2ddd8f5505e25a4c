#include "media/ffmpeg_input.hpp"

#include <array>

extern "C" {
#include <libavutil/intreadwrite.h>
}

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"

namespace lipmotion::media::detail {
namespace fs = std::filesystem;

FramePtr allocate_frame() {
  FramePtr frame(av_frame_alloc());
  if (!frame) throw std::bad_alloc();
  return frame;
}

std::string ffmpeg_error_text(int code) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> text{};
  av_strerror(code, text.data(), text.size());
  return text.data();
}

namespace {

const char* stream_kind(AVMediaType type) { return type == AVMEDIA_TYPE_AUDIO ? "audio" : "video"; }

}  // namespace

StreamDecoder::StreamDecoder(const fs::path& path, AVMediaType type, Damage damage) : path_(path) {
  require_readable_file(path);
  // FFmpeg's own messages would break the one-line error contract; they show only with --verbose.
  av_log_set_level(verbosity() == Verbosity::verbose ? AV_LOG_WARNING : AV_LOG_QUIET);

  AVFormatContext* opened = nullptr;
  int status = avformat_open_input(&opened, path.c_str(), nullptr, nullptr);
  if (status < 0) {
    throw Error("not a media file FFmpeg can read (" + ffmpeg_error_text(status) + ")", path);
  }
  format_.reset(opened);
  status = avformat_find_stream_info(format_.get(), nullptr);
  if (status < 0) {
    throw Error("cannot read the streams of this file (" + ffmpeg_error_text(status) + ")", path);
  }

  const AVCodec* decoder = nullptr;
  stream_index_ = av_find_best_stream(format_.get(), type, -1, -1, &decoder, 0);
  if (stream_index_ == AVERROR_STREAM_NOT_FOUND) {
    throw Error(std::string("no ") + stream_kind(type) + " stream in this file", path);
  }
  if (stream_index_ < 0 || decoder == nullptr) {
    throw Error(std::string("no decoder for the ") + stream_kind(type) + " stream (" +
                    ffmpeg_error_text(stream_index_ < 0 ? stream_index_ : AVERROR_DECODER_NOT_FOUND) + ")",
                path);
  }

  codec_.reset(avcodec_alloc_context3(decoder));
  if (!codec_) throw std::bad_alloc();
  status = avcodec_parameters_to_context(codec_.get(), stream()->codecpar);
  if (status < 0) throw Error("bad codec parameters (" + ffmpeg_error_text(status) + ")", path);
  codec_->pkt_timebase = stream()->time_base;
  if (damage == Damage::report) codec_->err_recognition |= AV_EF_EXPLODE;
  status = avcodec_open2(codec_.get(), decoder, nullptr);
  if (status < 0) {
    throw Error(std::string("cannot open the ") + stream_kind(type) + " decoder (" + ffmpeg_error_text(status) + ")",
                path);
  }
  packet_.reset(av_packet_alloc());
  if (!packet_) throw std::bad_alloc();
}

bool StreamDecoder::receive(AVFrame* frame) {
  for (;;) {
    int status = avcodec_receive_frame(codec_.get(), frame);
    if (status == 0) return true;
    if (status == AVERROR_EOF) return false;
    if (status != AVERROR(EAGAIN)) {
      throw_corrupt(status);
    }
    if (input_finished_) return false;
    status = av_read_frame(format_.get(), packet_.get());
    if (status == AVERROR_EOF) {
      input_finished_ = true;
      avcodec_send_packet(codec_.get(), nullptr);  // drain the frames the decoder still holds
      continue;
    }
    if (status < 0) throw Error("truncated or unreadable data (" + ffmpeg_error_text(status) + ")", path_);
    // Demuxers flag a packet that the file ends in the middle of. Other streams' packets count
    // too: a cut file is an error even where the cut falls in the stream we do not decode.
    if (packet_->flags & AV_PKT_FLAG_CORRUPT) {
      av_packet_unref(packet_.get());
      throw Error("truncated or corrupt data (a packet is cut short)", path_);
    }
    if (packet_->stream_index != stream_index_) {
      av_packet_unref(packet_.get());
      continue;
    }
    count_discarded_samples(*packet_);
    status = avcodec_send_packet(codec_.get(), packet_.get());
    av_packet_unref(packet_.get());
    if (status < 0 && status != AVERROR(EAGAIN)) {
      throw_corrupt(status);
    }
  }
}

void StreamDecoder::count_discarded_samples(const AVPacket& packet) {
  std::size_t size = 0;
  const std::uint8_t* data = av_packet_get_side_data(&packet, AV_PKT_DATA_SKIP_SAMPLES, &size);
  if (data == nullptr || size < 8) return;
  start_discarded_ += AV_RL32(data);
  end_discarded_ += AV_RL32(data + 4);
}

void StreamDecoder::throw_corrupt(int status) const {
  throw Error("truncated or corrupt " + std::string(stream_kind(codec_->codec_type)) + " data (" +
                  ffmpeg_error_text(status) + ")",
              path_);
}

double StreamDecoder::seconds_from_start(std::int64_t timestamp) const {
  const std::int64_t start = format_->start_time == AV_NOPTS_VALUE
                                 ? 0
                                 : av_rescale_q(format_->start_time, AV_TIME_BASE_Q, stream()->time_base);
  return static_cast<double>(timestamp - start) * av_q2d(stream()->time_base);
}

double StreamDecoder::declared_duration() const {
  if (stream()->duration != AV_NOPTS_VALUE)
    return static_cast<double>(stream()->duration) * av_q2d(stream()->time_base);
  if (format_->duration != AV_NOPTS_VALUE) return static_cast<double>(format_->duration) / AV_TIME_BASE;
  return -1.0;
}

}  // namespace lipmotion::media::detail
