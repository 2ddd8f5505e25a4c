#include "media/video_decoder.hpp"

#include <cmath>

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
  explicit Impl(const fs::path& path) : decoder(path, AVMEDIA_TYPE_VIDEO), frame(media_detail::allocate_frame()) {}

  media_detail::StreamDecoder decoder;
  media_detail::FramePtr frame;
  std::unique_ptr<SwsContext, ScalerDeleter> scaler;
  FrameRate rate;
  std::int64_t frames_decoded = 0;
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
    return false;
  }
  impl_->scaler.reset(sws_getCachedContext(impl_->scaler.release(), frame->width, frame->height,
                                           static_cast<AVPixelFormat>(frame->format), frame->width,
                                           frame->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr,
                                           nullptr));
  if (!impl_->scaler) throw Error("cannot convert the video's pixel format to RGB", path());
  const std::size_t bytes = static_cast<std::size_t>(frame->width) * static_cast<std::size_t>(frame->height) * 3;
  if (out.rgb.size() != bytes) out.rgb.resize(bytes);
  out.width = frame->width;
  out.height = frame->height;
  std::uint8_t* destination[1] = {out.rgb.data()};
  const int destination_stride[1] = {frame->width * 3};
  sws_scale(impl_->scaler.get(), frame->data, frame->linesize, 0, frame->height, destination, destination_stride);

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
