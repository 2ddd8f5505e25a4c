#include "media/video_writer.hpp"

#include <algorithm>
#include <cstring>
#include <system_error>

#include <unistd.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/log.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion::media {
namespace fs = std::filesystem;

void VideoWriterOptions::validate() const {
  if (crf < 0 || crf > 51) throw UsageError(fmt::format("--crf must be 0..51, not {}", crf));
  if (preset.empty()) throw UsageError("the x264 preset is empty");
}

namespace {

struct OutputDeleter {
  void operator()(AVFormatContext* context) const {
    if (context->pb) avio_closep(&context->pb);
    avformat_free_context(context);
  }
};
struct ScalerDeleter {
  void operator()(SwsContext* context) const { sws_freeContext(context); }
};

}  // namespace

struct VideoWriter::Impl {
  fs::path target, temporary;
  std::unique_ptr<AVFormatContext, OutputDeleter> format;
  std::unique_ptr<AVCodecContext, media::detail::CodecContextDeleter> video, audio;
  AVStream* video_stream = nullptr;
  AVStream* audio_stream = nullptr;
  std::unique_ptr<SwsContext, ScalerDeleter> scaler;
  media::detail::FramePtr picture, sound;
  std::unique_ptr<AVPacket, media::detail::PacketDeleter> packet{av_packet_alloc()};
  int width = 0, height = 0;
  FrameRate fps;
  VideoWriterOptions options;
  std::vector<float> samples;
  int sample_rate = 0;
  std::size_t samples_sent = 0;
  std::int64_t frames = 0;
  bool header_written = false, finished = false;

  [[noreturn]] void fail(const std::string& what, int status) const {
    throw Error(what + " (" + media::detail::ffmpeg_error_text(status) + ")", target);
  }

  void write_packets(AVCodecContext* codec, AVStream* stream) {
    for (;;) {
      const int status = avcodec_receive_packet(codec, packet.get());
      if (status == AVERROR(EAGAIN) || status == AVERROR_EOF) return;
      if (status < 0) fail("cannot encode", status);
      // Every video frame lasts one frame period: without it the muxer gives the last frame no
      // duration and the MP4's edit list drops it.
      if (codec == video.get() && packet->duration <= 0) packet->duration = 1;
      av_packet_rescale_ts(packet.get(), codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int written = av_interleaved_write_frame(format.get(), packet.get());
      if (written < 0) fail("cannot write the video file", written);
    }
  }

  void open_audio() {
    const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_MP2);
    if (!codec) throw Error("FFmpeg has neither an AAC nor an MP2 encoder", target);
    audio.reset(avcodec_alloc_context3(codec));
    audio->sample_rate = sample_rate;
    av_channel_layout_default(&audio->ch_layout, 1);
    audio->sample_fmt = codec->sample_fmts ? codec->sample_fmts[0] : AV_SAMPLE_FMT_FLTP;
    audio->bit_rate = 96000;
    audio->time_base = AVRational{1, sample_rate};
    if (format->oformat->flags & AVFMT_GLOBALHEADER) audio->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    int status = avcodec_open2(audio.get(), codec, nullptr);
    if (status < 0) fail("cannot open the audio encoder", status);
    audio_stream = avformat_new_stream(format.get(), nullptr);
    audio_stream->time_base = audio->time_base;
    status = avcodec_parameters_from_context(audio_stream->codecpar, audio.get());
    if (status < 0) fail("cannot set up the audio stream", status);
    sound = media::detail::allocate_frame();
  }

  // Encodes the audio up to `until` samples (all of it when until >= size).
  void send_audio(std::size_t until) {
    if (!audio) return;
    until = std::min(until, samples.size());
    const int chunk = audio->frame_size > 0 ? audio->frame_size : 1024;
    while (samples_sent < until) {
      const int count = int(std::min<std::size_t>(std::size_t(chunk), samples.size() - samples_sent));
      AVFrame* f = sound.get();
      av_frame_unref(f);
      f->nb_samples = audio->frame_size > 0 ? chunk : count;
      f->format = audio->sample_fmt;
      f->sample_rate = sample_rate;
      av_channel_layout_copy(&f->ch_layout, &audio->ch_layout);
      int status = av_frame_get_buffer(f, 0);
      if (status < 0) fail("cannot allocate audio", status);
      const float* in = samples.data() + samples_sent;
      for (int i = 0; i < f->nb_samples; ++i) {
        const float v = i < count ? std::clamp(in[i] / 32768.0f, -1.0f, 1.0f) : 0.0f;
        switch (audio->sample_fmt) {
          case AV_SAMPLE_FMT_FLTP:
          case AV_SAMPLE_FMT_FLT:
            reinterpret_cast<float*>(f->data[0])[i] = v;
            break;
          case AV_SAMPLE_FMT_S16P:
          case AV_SAMPLE_FMT_S16:
            reinterpret_cast<std::int16_t*>(f->data[0])[i] = std::int16_t(v * 32767.0f);
            break;
          default:
            throw Error("the audio encoder wants an unsupported sample format", target);
        }
      }
      f->pts = std::int64_t(samples_sent);
      status = avcodec_send_frame(audio.get(), f);
      if (status < 0) fail("cannot encode the audio", status);
      write_packets(audio.get(), audio_stream);
      samples_sent += std::size_t(count);
    }
  }

  void start() {
    if (header_written) return;
    if (!samples.empty()) open_audio();
    if (!(format->oformat->flags & AVFMT_NOFILE)) {
      const int status = avio_open(&format->pb, temporary.c_str(), AVIO_FLAG_WRITE);
      if (status < 0) fail("cannot create the video file", status);
    }
    const int status = avformat_write_header(format.get(), nullptr);
    if (status < 0) fail("cannot write the video header", status);
    header_written = true;
  }
};

VideoWriter::VideoWriter(const fs::path& path, int width, int height, FrameRate fps, const VideoWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  // x264 reports its settings and statistics at info level: quiet unless asked, as the decoders are.
  av_log_set_level(verbosity() == Verbosity::verbose ? AV_LOG_WARNING : AV_LOG_QUIET);
  Impl& m = *impl_;
  m.target = path;
  m.options = options;
  m.fps = fps;
  m.width = width & ~1;
  m.height = height & ~1;
  if (m.width < 2 || m.height < 2) throw Error(fmt::format("cannot encode {}x{} frames", width, height), path);
  if (fps.num <= 0 || fps.den <= 0) throw Error("the frame rate must be positive", path);
  m.temporary = path.parent_path() / fmt::format(".{}.tmp.{}", path.filename().string(), ::getpid());
  AVFormatContext* context = nullptr;
  int status = avformat_alloc_output_context2(&context, nullptr, nullptr, path.c_str());
  if (status < 0 || !context) {
    throw Error("FFmpeg cannot write this kind of file (name it .mp4, .mkv or .mov)", path);
  }
  m.format.reset(context);

  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!codec) throw Error("FFmpeg has no H.264 encoder", path);
  m.video.reset(avcodec_alloc_context3(codec));
  AVCodecContext* v = m.video.get();
  v->width = m.width;
  v->height = m.height;
  v->pix_fmt = AV_PIX_FMT_YUV420P;
  v->time_base = AVRational{int(fps.den), int(fps.num)};
  v->framerate = AVRational{int(fps.num), int(fps.den)};
  v->gop_size = 250;
  // One thread: lipmotion runs clips in parallel itself, and x264's frame threads add latency
  // that a short clip never amortises.
  v->thread_count = 1;
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) v->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(v->priv_data, "preset", options.preset.c_str(), 0);
  av_opt_set(v->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
  status = avcodec_open2(v, codec, nullptr);
  if (status < 0) m.fail("cannot open the H.264 encoder", status);
  m.video_stream = avformat_new_stream(m.format.get(), nullptr);
  m.video_stream->time_base = v->time_base;
  status = avcodec_parameters_from_context(m.video_stream->codecpar, v);
  if (status < 0) m.fail("cannot set up the video stream", status);

  m.picture = media::detail::allocate_frame();
  m.picture->format = v->pix_fmt;
  m.picture->width = m.width;
  m.picture->height = m.height;
  status = av_frame_get_buffer(m.picture.get(), 0);
  if (status < 0) m.fail("cannot allocate a frame", status);
  m.scaler.reset(sws_getContext(m.width, m.height, AV_PIX_FMT_RGB24, m.width, m.height, AV_PIX_FMT_YUV420P,
                                SWS_BILINEAR, nullptr, nullptr, nullptr));
  if (!m.scaler) throw Error("cannot convert RGB frames for H.264", path);
}

VideoWriter::~VideoWriter() {
  if (impl_ && !impl_->finished) {
    impl_->format.reset();
    std::error_code ignored;
    fs::remove(impl_->temporary, ignored);
  }
}

void VideoWriter::set_audio(std::vector<float> samples, int sample_rate) {
  if (impl_->header_written) throw Error("audio must be given before the first frame", impl_->target);
  if (sample_rate <= 0) throw Error("the audio sample rate must be positive", impl_->target);
  impl_->samples = std::move(samples);
  impl_->sample_rate = sample_rate;
}

void VideoWriter::write_frame(const std::uint8_t* rgb, std::ptrdiff_t stride) {
  Impl& m = *impl_;
  m.start();
  int status = av_frame_make_writable(m.picture.get());
  if (status < 0) m.fail("cannot write a frame", status);
  const std::uint8_t* source[1] = {rgb};
  const int source_stride[1] = {int(stride)};
  sws_scale(m.scaler.get(), source, source_stride, 0, m.height, m.picture->data, m.picture->linesize);
  m.picture->pts = m.frames;
  // Keep the audio a little ahead of the video so the muxer interleaves them closely.
  m.send_audio(std::size_t(m.fps.frame_time(m.frames + 1) * m.sample_rate));
  status = avcodec_send_frame(m.video.get(), m.picture.get());
  if (status < 0) m.fail("cannot encode a frame", status);
  m.write_packets(m.video.get(), m.video_stream);
  ++m.frames;
}

void VideoWriter::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  if (m.frames == 0) throw Error("no frames to write", m.target);
  m.send_audio(m.samples.size());
  int status = avcodec_send_frame(m.video.get(), nullptr);
  if (status < 0) m.fail("cannot flush the video encoder", status);
  m.write_packets(m.video.get(), m.video_stream);
  if (m.audio) {
    status = avcodec_send_frame(m.audio.get(), nullptr);
    if (status < 0) m.fail("cannot flush the audio encoder", status);
    m.write_packets(m.audio.get(), m.audio_stream);
  }
  status = av_write_trailer(m.format.get());
  if (status < 0) m.fail("cannot finish the video file", status);
  avio_closep(&m.format->pb);
  std::error_code error;
  fs::rename(m.temporary, m.target, error);
  if (error) throw Error("cannot move the finished video into place (" + error.message() + ")", m.target);
  m.finished = true;
}

std::int64_t VideoWriter::frames_written() const { return impl_->frames; }

}  // namespace lipmotion::media
