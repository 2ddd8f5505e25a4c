#include "media/video_decoder.hpp"

#include <cmath>
#include <cstring>

extern "C" {
#include <libswscale/swscale.h>
}

#include "core/error.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion {
namespace fs = std::filesystem;

struct ScalerDeleter {
  void operator()(SwsContext* context) const { sws_freeContext(context); }
};

struct VideoDecoder::Impl {
  // Damaged video frames are concealed, as FFmpeg's tools do: genuine recordings hold some (one
  // GRID s1 clip has a damaged frame mid-stream). A damaged last frame means the file was cut.
  explicit Impl(const fs::path& path)
      : decoder(path, AVMEDIA_TYPE_VIDEO, media_detail::StreamDecoder::Damage::conceal),
        frame(media_detail::allocate_frame()) {}

  media_detail::StreamDecoder decoder;
  media_detail::FramePtr frame;
  // libswscale's vector code writes past the end of unpadded rows, so it converts into this
  // padded, aligned frame and the rows are copied out packed.
  media_detail::FramePtr rgb = media_detail::allocate_frame();
  std::unique_ptr<SwsContext, ScalerDeleter> scaler;
  FrameRate rate;
  std::int64_t frames_decoded = 0;
  std::int64_t damaged_frames = 0;
  bool last_frame_damaged = false;
};

namespace {

bool usable(AVRational rate) { return rate.num > 0 && rate.den > 0; }

}  // namespace

VideoDecoder::VideoDecoder(const fs::path& path) : impl_(std::make_unique<Impl>(path)) {
  const AVStream* stream = impl_->decoder.stream();
  AVRational rate = usable(stream->avg_frame_rate) ? stream->avg_frame_rate : stream->r_frame_rate;
  if (!usable(rate)) throw Error("the video stream has no frame rate", path);
  av_reduce(&rate.num, &rate.den, rate.num, rate.den, INT32_MAX);
  impl_->rate = FrameRate{rate.num, rate.den};
}

VideoDecoder::~VideoDecoder() = default;
VideoDecoder::VideoDecoder(VideoDecoder&&) noexcept = default;
VideoDecoder& VideoDecoder::operator=(VideoDecoder&&) noexcept = default;

const fs::path& VideoDecoder::path() const { return impl_->decoder.path(); }
FrameRate VideoDecoder::frame_rate() const { return impl_->rate; }
int VideoDecoder::width() const { return impl_->decoder.codec()->width; }
int VideoDecoder::height() const { return impl_->decoder.codec()->height; }
std::int64_t VideoDecoder::damaged_frames() const { return impl_->damaged_frames; }
double VideoDecoder::duration() const { return impl_->decoder.declared_duration(); }

std::int64_t VideoDecoder::frame_count_estimate() const {
  const std::int64_t counted = impl_->decoder.stream()->nb_frames;
  if (counted > 0) return counted;
  const double seconds = duration();
  return seconds > 0 ? std::llround(seconds * impl_->rate.value()) : 0;
}

bool VideoDecoder::next_frame(VideoFrame& out) {
  AVFrame* frame = impl_->frame.get();
  if (!impl_->decoder.receive(frame)) {
    if (impl_->frames_decoded == 0) throw Error("no video frames in this file", path());
    if (impl_->last_frame_damaged) throw Error("truncated video: the last frame is incomplete", path());
    return false;
  }
  impl_->scaler.reset(sws_getCachedContext(impl_->scaler.release(), frame->width, frame->height,
                                           static_cast<AVPixelFormat>(frame->format), frame->width,
                                           frame->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr,
                                           nullptr));
  if (!impl_->scaler) throw Error("cannot convert the video's pixel format to RGB", path());
  AVFrame* rgb = impl_->rgb.get();
  if (rgb->width != frame->width || rgb->height != frame->height) {
    av_frame_unref(rgb);
    rgb->format = AV_PIX_FMT_RGB24;
    rgb->width = frame->width;
    rgb->height = frame->height;
    if (av_frame_get_buffer(rgb, 64) < 0) throw std::bad_alloc();
  }
  sws_scale(impl_->scaler.get(), frame->data, frame->linesize, 0, frame->height, rgb->data, rgb->linesize);

  const std::size_t row_bytes = static_cast<std::size_t>(frame->width) * 3;
  const std::size_t bytes = row_bytes * static_cast<std::size_t>(frame->height);
  if (out.rgb.size() != bytes) out.rgb.resize(bytes);
  out.width = frame->width;
  out.height = frame->height;
  for (int y = 0; y < frame->height; ++y) {
    std::memcpy(out.rgb.data() + static_cast<std::size_t>(y) * row_bytes, rgb->data[0] + static_cast<std::ptrdiff_t>(y) * rgb->linesize[0],
                row_bytes);
  }

  out.damaged = frame->decode_error_flags != 0;
  impl_->last_frame_damaged = out.damaged;
  impl_->damaged_frames += out.damaged ? 1 : 0;
  out.index = impl_->frames_decoded++;
  out.time = frame->best_effort_timestamp != AV_NOPTS_VALUE
                 ? impl_->decoder.seconds_from_start(frame->best_effort_timestamp)
                 : impl_->rate.frame_time(out.index);
  av_frame_unref(frame);
  return true;
}

std::vector<VideoFrame> read_video_frames(const fs::path& path) {
  VideoDecoder decoder(path);
  std::vector<VideoFrame> frames;
  if (decoder.frame_count_estimate() > 0) frames.reserve(static_cast<std::size_t>(decoder.frame_count_estimate()));
  VideoFrame frame;
  while (decoder.next_frame(frame)) frames.push_back(frame);
  return frames;
}

}  // namespace lipmotion
