#include "media/video_decoder.hpp"

#include <cmath>
#include <cstring>

extern "C" {
#include <libavutil/display.h>
#include <libswscale/swscale.h>
}

#include "core/error.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion::media {
namespace fs = std::filesystem;

struct ScalerDeleter {
  void operator()(SwsContext* context) const { sws_freeContext(context); }
};

namespace {

bool usable(AVRational rate) { return rate.num > 0 && rate.den > 0; }

// Quarter turns clockwise that make the stored picture upright, from the stream's display matrix
// (FFmpeg 5.1 exports a MOV/MP4 `rotate` tag as one). Phones write only quarter turns; other
// angles round to the nearest.
int quarter_turns_to_display(const AVStream& stream) {
  std::size_t size = 0;  // FFmpeg 5.1's API (Debian 12); 7.0 moved it to codecpar->coded_side_data
  const auto* matrix =
      reinterpret_cast<const std::int32_t*>(av_stream_get_side_data(&stream, AV_PKT_DATA_DISPLAYMATRIX, &size));
  if (matrix == nullptr || size < 9 * sizeof(std::int32_t)) return 0;
  // av_display_rotation_get() measures counterclockwise.
  const double counterclockwise = av_display_rotation_get(matrix);
  if (std::isnan(counterclockwise)) return 0;
  return static_cast<int>(((std::lround(-counterclockwise / 90.0) % 4) + 4) % 4);
}

// Copies the packed RGB picture `source` (width x height, `stride` bytes a row) into `out`,
// turned clockwise by `quarter_turns`.
void copy_turned(const std::uint8_t* source, int stride, int width, int height, int quarter_turns, VideoFrame& out) {
  const bool sideways = quarter_turns % 2 == 1;
  out.width = sideways ? height : width;
  out.height = sideways ? width : height;
  // Where the stored pixel of the output's top-left corner is, and how far a step right and a
  // step down in the output moves through the stored picture.
  const std::ptrdiff_t last_row = static_cast<std::ptrdiff_t>(height - 1) * stride;
  const std::ptrdiff_t last_column = static_cast<std::ptrdiff_t>(width - 1) * 3;
  std::ptrdiff_t origin = 0, right = 3, down = stride;
  if (quarter_turns == 1) origin = last_row, right = -stride, down = 3;
  if (quarter_turns == 2) origin = last_row + last_column, right = -3, down = -stride;
  if (quarter_turns == 3) origin = last_column, right = stride, down = -3;

  const std::size_t row_bytes = static_cast<std::size_t>(out.width) * 3;
  out.rgb.resize(row_bytes * static_cast<std::size_t>(out.height));
  for (int y = 0; y < out.height; ++y) {
    std::uint8_t* target = out.rgb.data() + static_cast<std::size_t>(y) * row_bytes;
    const std::uint8_t* from = source + origin + static_cast<std::ptrdiff_t>(y) * down;
    if (right == 3) {
      std::memcpy(target, from, row_bytes);
      continue;
    }
    for (int x = 0; x < out.width; ++x, target += 3, from += right) std::memcpy(target, from, 3);
  }
}

}  // namespace

struct VideoDecoder::Impl {
  // Damaged video frames are concealed, as FFmpeg's tools do: genuine recordings hold some (one
  // GRID s1 clip has a damaged frame mid-stream). A damaged last frame means the file was cut.
  explicit Impl(const fs::path& path)
      : decoder(path, AVMEDIA_TYPE_VIDEO, media::detail::StreamDecoder::Damage::conceal) {}

  // Decodes the next frame into `ahead` and gives it its slot; false at the end of the stream.
  bool decode_ahead();

  media::detail::StreamDecoder decoder;
  // Slots are the frames at the nominal rate (next_frame()), chosen as FFmpeg's fps filter
  // chooses: consumers count frames at frame_rate(), so a frame a phone's camera delivered late
  // or dropped must not shift every later one. `shown` fills the slots up to the next decoded
  // frame's, `ahead`.
  media::detail::FramePtr shown = media::detail::allocate_frame();
  media::detail::FramePtr ahead = media::detail::allocate_frame();
  std::int64_t shown_slot = -1;
  std::int64_t ahead_slot = -1;
  bool has_ahead = false;
  std::int64_t first_timestamp = AV_NOPTS_VALUE;
  double first_time = 0.0;
  std::int64_t next_slot = 0;
  // libswscale's vector code writes past the end of unpadded rows, so it converts into this
  // padded, aligned frame and the rows are copied out packed.
  media::detail::FramePtr rgb = media::detail::allocate_frame();
  std::unique_ptr<SwsContext, ScalerDeleter> scaler;
  FrameRate rate;
  int quarter_turns = 0;
  std::int64_t frames_decoded = 0;
  std::int64_t damaged_frames = 0;
  bool last_frame_damaged = false;
};

bool VideoDecoder::Impl::decode_ahead() {
  av_frame_unref(ahead.get());
  has_ahead = decoder.receive(ahead.get());
  if (!has_ahead) return false;
  const bool damaged = ahead->decode_error_flags != 0;
  last_frame_damaged = damaged;
  damaged_frames += damaged ? 1 : 0;
  const std::int64_t timestamp = ahead->best_effort_timestamp;
  if (frames_decoded++ == 0 && timestamp != AV_NOPTS_VALUE) {
    first_timestamp = timestamp;
    first_time = decoder.seconds_from_start(timestamp);
  }
  ahead_slot =
      timestamp == AV_NOPTS_VALUE || first_timestamp == AV_NOPTS_VALUE
          ? ahead_slot + 1
          : av_rescale_q_rnd(timestamp - first_timestamp, decoder.stream()->time_base,
                             AVRational{static_cast<int>(rate.den), static_cast<int>(rate.num)}, AV_ROUND_NEAR_INF);
  return true;
}

VideoDecoder::VideoDecoder(const fs::path& path) : impl_(std::make_unique<Impl>(path)) {
  const AVStream* stream = impl_->decoder.stream();
  // FFmpeg's guess of the nominal rate, not the average: a constant-rate file's average is off
  // whenever its duration leaves out the last frame's, and a variable-rate one's is no rate its
  // frames were taken at. Frames are resampled to this rate by timestamp (next_frame()).
  AVRational rate = av_guess_frame_rate(impl_->decoder.format(), impl_->decoder.stream(), nullptr);
  if (!usable(rate)) rate = stream->avg_frame_rate;
  if (!usable(rate)) throw Error("the video stream has no frame rate", path);
  av_reduce(&rate.num, &rate.den, rate.num, rate.den, INT32_MAX);
  impl_->rate = FrameRate{rate.num, rate.den};
  impl_->quarter_turns = quarter_turns_to_display(*stream);
}

VideoDecoder::~VideoDecoder() = default;
VideoDecoder::VideoDecoder(VideoDecoder&&) noexcept = default;
VideoDecoder& VideoDecoder::operator=(VideoDecoder&&) noexcept = default;

const fs::path& VideoDecoder::path() const { return impl_->decoder.path(); }
FrameRate VideoDecoder::frame_rate() const { return impl_->rate; }
int VideoDecoder::width() const {
  return impl_->quarter_turns % 2 == 1 ? impl_->decoder.codec()->height : impl_->decoder.codec()->width;
}
int VideoDecoder::height() const {
  return impl_->quarter_turns % 2 == 1 ? impl_->decoder.codec()->width : impl_->decoder.codec()->height;
}
std::int64_t VideoDecoder::damaged_frames() const { return impl_->damaged_frames; }
double VideoDecoder::duration() const { return impl_->decoder.declared_duration(); }

std::int64_t VideoDecoder::frame_count_estimate() const {
  const std::int64_t counted = impl_->decoder.stream()->nb_frames;
  if (counted > 0) return counted;
  const double seconds = duration();
  return seconds > 0 ? std::llround(seconds * impl_->rate.value()) : 0;
}

bool VideoDecoder::next_frame(VideoFrame& out) {
  Impl& impl = *impl_;
  if (impl.frames_decoded == 0 && !impl.decode_ahead()) throw Error("no video frames in this file", path());
  while (impl.has_ahead && impl.ahead_slot <= impl.next_slot) {
    std::swap(impl.shown, impl.ahead);
    impl.shown_slot = impl.ahead_slot;
    impl.decode_ahead();
  }
  if (!impl.has_ahead && impl.next_slot > impl.shown_slot) {
    if (impl.last_frame_damaged) throw Error("truncated video: the last frame is incomplete", path());
    return false;
  }

  const AVFrame* frame = impl.shown.get();
  impl.scaler.reset(sws_getCachedContext(impl.scaler.release(), frame->width, frame->height,
                                         static_cast<AVPixelFormat>(frame->format), frame->width, frame->height,
                                         AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr, nullptr));
  if (!impl.scaler) throw Error("cannot convert the video's pixel format to RGB", path());
  AVFrame* rgb = impl.rgb.get();
  if (rgb->width != frame->width || rgb->height != frame->height) {
    av_frame_unref(rgb);
    rgb->format = AV_PIX_FMT_RGB24;
    rgb->width = frame->width;
    rgb->height = frame->height;
    if (av_frame_get_buffer(rgb, 64) < 0) throw std::bad_alloc();
  }
  sws_scale(impl.scaler.get(), frame->data, frame->linesize, 0, frame->height, rgb->data, rgb->linesize);
  copy_turned(rgb->data[0], rgb->linesize[0], frame->width, frame->height, impl.quarter_turns, out);

  out.damaged = frame->decode_error_flags != 0;
  out.index = impl.next_slot++;
  out.time = impl.first_time + impl.rate.frame_time(out.index);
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

}  // namespace lipmotion::media
