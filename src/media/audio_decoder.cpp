#include "media/audio_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswresample/swresample.h>
}

#include "core/error.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion::media {
namespace fs = std::filesystem;
using media::detail::ffmpeg_error_text;

namespace {

struct ResamplerDeleter {
  void operator()(SwrContext* context) const { swr_free(&context); }
};
using ResamplerPtr = std::unique_ptr<SwrContext, ResamplerDeleter>;

// A resampler from the decoded frames' format to mono float at `rate`, mixing every input channel
// with weight 1/channels (FFmpeg's default stereo downmix would add L and R at 0.707 each).
ResamplerPtr make_resampler(const AVFrame& frame, int rate, const fs::path& path) {
  AVChannelLayout input_layout{};
  if (frame.ch_layout.order == AV_CHANNEL_ORDER_UNSPEC || frame.ch_layout.nb_channels <= 0) {
    av_channel_layout_default(&input_layout, std::max(frame.ch_layout.nb_channels, 1));
  } else {
    av_channel_layout_copy(&input_layout, &frame.ch_layout);
  }
  AVChannelLayout mono = AV_CHANNEL_LAYOUT_MONO;  // not const: FFmpeg 5.1 takes a mutable pointer
  SwrContext* raw = nullptr;
  int status = swr_alloc_set_opts2(&raw, &mono, AV_SAMPLE_FMT_FLT, rate, &input_layout,
                                   static_cast<AVSampleFormat>(frame.format), frame.sample_rate, 0, nullptr);
  ResamplerPtr resampler(raw);
  const int channels = input_layout.nb_channels;
  av_channel_layout_uninit(&input_layout);
  if (status < 0) throw Error("cannot set up resampling (" + ffmpeg_error_text(status) + ")", path);
  const std::vector<double> mean_of_channels(static_cast<std::size_t>(channels), 1.0 / channels);
  status = swr_set_matrix(resampler.get(), mean_of_channels.data(), channels);
  if (status >= 0) status = swr_init(resampler.get());
  if (status < 0) throw Error("cannot set up resampling (" + ffmpeg_error_text(status) + ")", path);
  return resampler;
}

// Resamples `frame` (or flushes the resampler's tail when null) onto the end of `samples`.
void append_resampled(SwrContext* resampler, const AVFrame* frame, std::vector<float>& samples, const fs::path& path) {
  const int input_count = frame ? frame->nb_samples : 0;
  const int capacity = swr_get_out_samples(resampler, input_count);
  if (capacity <= 0) return;
  const std::size_t old_size = samples.size();
  samples.resize(old_size + static_cast<std::size_t>(capacity));
  auto* output = reinterpret_cast<std::uint8_t*>(samples.data() + old_size);
  const int produced =
      swr_convert(resampler, &output, capacity,
                  frame ? const_cast<const std::uint8_t**>(frame->extended_data) : nullptr, input_count);
  if (produced < 0) throw Error("resampling failed (" + ffmpeg_error_text(produced) + ")", path);
  samples.resize(old_size + static_cast<std::size_t>(produced));
}

// The longest frame of the file's other streams, in seconds: how much later than this stream
// the container's end may fall when the streams end together.
double longest_other_frame(const media::detail::StreamDecoder& decoder) {
  double longest = 0.0;
  for (unsigned i = 0; i < decoder.format()->nb_streams; ++i) {
    const AVStream* other = decoder.format()->streams[i];
    if (other == decoder.stream()) continue;
    const AVCodecParameters& codec = *other->codecpar;
    double frame = 0.0;
    if (codec.codec_type == AVMEDIA_TYPE_VIDEO) {
      const AVRational rate = other->avg_frame_rate.num > 0 ? other->avg_frame_rate : other->r_frame_rate;
      if (rate.num > 0 && rate.den > 0) frame = av_q2d(av_inv_q(rate));
    } else if (codec.codec_type == AVMEDIA_TYPE_AUDIO && codec.frame_size > 0 && codec.sample_rate > 0) {
      frame = static_cast<double>(codec.frame_size) / codec.sample_rate;
    }
    longest = std::max(longest, frame);
  }
  return longest;
}

// How much shorter than its declared duration a complete stream may decode, in seconds. What
// FFmpeg declares counts samples that decoding drops or never had: the encoder's delay and the
// last frame's padding (the codec parameters or the packets' skip-samples side data, whichever
// says more: formats report them in either), up to one codec frame more where the container
// counts whole frames and signals no padding (an MP3 without its LAME tag), and the declaration's
// rounding to the stream's time base. A duration that is the container's, not the stream's, is
// the end of its longest stream, which may outlast this one by its last frame. Anything more is
// missing data: a cut file.
double shortfall_allowed(const media::detail::StreamDecoder& decoder, int largest_decoded_frame, int sample_rate) {
  const AVCodecParameters& codec = *decoder.stream()->codecpar;
  const std::int64_t padding = std::max<std::int64_t>(codec.initial_padding, decoder.start_samples_discarded()) +
                               std::max<std::int64_t>(codec.trailing_padding, decoder.end_samples_discarded());
  const int frame = codec.frame_size > 0 ? codec.frame_size : largest_decoded_frame;
  const double rounding = std::max(av_q2d(decoder.stream()->time_base), 1.0 / AV_TIME_BASE);
  const double other_streams = decoder.declares_stream_duration() ? 0.0 : longest_other_frame(decoder);
  return static_cast<double>(padding + frame) / sample_rate + rounding + other_streams;
}

// Whether an Ogg file ends with a whole page flagged end-of-stream, as every writer ends one. Ogg
// declares the duration of its last page, so a cut file's duration matches what it holds: only
// its end shows the cut.
bool ogg_ends_with_last_page(const fs::path& path) {
  // A page holds a 27-byte header, up to 255 lacing values and up to 255 x 255 bytes of data.
  constexpr std::size_t header = 27;
  constexpr std::size_t largest_page = header + 255 + 255 * 255;
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const auto size = static_cast<std::size_t>(std::max<std::streamoff>(in.tellg(), 0));
  const std::size_t length = std::min(size, largest_page);
  std::string tail(length, '\0');
  in.seekg(static_cast<std::streamoff>(size - length));
  in.read(tail.data(), static_cast<std::streamsize>(length));
  if (!in) return false;
  // The last page is the one that ends exactly at the end of the file; "OggS" can also occur
  // inside page data, so every candidate is measured.
  for (std::size_t from = length; from > 0;) {
    const std::size_t at = tail.rfind("OggS", from - 1);
    if (at == std::string::npos) break;
    from = at;
    if (at + header > length) continue;
    const auto segments = static_cast<std::uint8_t>(tail[at + 26]);
    if (at + header + segments > length) continue;
    std::size_t end = at + header + segments;
    for (std::size_t i = 0; i < segments; ++i) end += static_cast<std::uint8_t>(tail[at + header + i]);
    if (end == length) return (static_cast<std::uint8_t>(tail[at + 5]) & 0x04) != 0;
  }
  return false;
}

// Throws when the stream decoded is shorter than the file declares, beyond what padding explains.
void require_complete(const media::detail::StreamDecoder& decoder, std::int64_t decoded_samples, int largest_frame,
                      int sample_rate) {
  const fs::path& path = decoder.path();
  if (std::string_view(decoder.format()->iformat->name) == "ogg" && !ogg_ends_with_last_page(path)) {
    throw Error("truncated audio: the Ogg stream ends without its last page", path);
  }
  // Durations estimated from the bit rate or from the last timestamps in the file are measured on
  // whatever it holds, and say nothing of a cut.
  if (decoder.format()->duration_estimation_method != AVFMT_DURATION_FROM_STREAM) return;
  const double declared = decoder.declared_duration();
  const double decoded = static_cast<double>(decoded_samples) / sample_rate;
  if (declared > 0 && decoded + shortfall_allowed(decoder, largest_frame, sample_rate) < declared) {
    throw Error("truncated audio: the file declares " + std::to_string(declared) + " s but holds " +
                    std::to_string(decoded) + " s",
                path);
  }
}

}  // namespace

AudioClip decode_audio(const fs::path& path, int sample_rate) {
  if (sample_rate <= 0) throw UsageError("the sample rate must be positive, not " + std::to_string(sample_rate));
  // A damaged audio frame is an error, not a gap: the MFCC and the alignment would silently shift.
  media::detail::StreamDecoder decoder(path, AVMEDIA_TYPE_AUDIO, media::detail::StreamDecoder::Damage::report);
  AudioClip clip;
  clip.sample_rate = sample_rate;
  clip.source_sample_rate = decoder.codec()->sample_rate;
  clip.source_channels = decoder.codec()->ch_layout.nb_channels;

  media::detail::FramePtr frame = media::detail::allocate_frame();
  ResamplerPtr resampler;
  int resampler_rate = 0;
  int resampler_channels = 0;
  int resampler_format = -1;
  std::int64_t decoded_input_samples = 0;
  int largest_frame = 0;
  bool first = true;
  while (decoder.receive(frame.get())) {
    if (first) {
      if (frame->best_effort_timestamp != AV_NOPTS_VALUE) {
        clip.start_time = decoder.seconds_from_start(frame->best_effort_timestamp);
      }
      clip.source_sample_rate = frame->sample_rate;
      clip.source_channels = frame->ch_layout.nb_channels;
      first = false;
    }
    if (!resampler) {
      resampler = make_resampler(*frame, sample_rate, path);
      resampler_rate = frame->sample_rate;
      resampler_channels = frame->ch_layout.nb_channels;
      resampler_format = frame->format;
    } else if (frame->sample_rate != resampler_rate || frame->ch_layout.nb_channels != resampler_channels ||
               frame->format != resampler_format) {
      throw Error("the audio format changes in the middle of the stream", path);
    }
    decoded_input_samples += frame->nb_samples;
    largest_frame = std::max(largest_frame, frame->nb_samples);
    append_resampled(resampler.get(), frame.get(), clip.samples, path);
    av_frame_unref(frame.get());
  }
  if (resampler) append_resampled(resampler.get(), nullptr, clip.samples, path);
  if (clip.samples.empty()) throw Error("no audio samples in this file", path);

  require_complete(decoder, decoded_input_samples, largest_frame, clip.source_sample_rate);
  for (float& sample : clip.samples) sample = std::clamp(std::nearbyint(sample * 32768.0f), -32768.0f, 32767.0f);
  return clip;
}

int audio_sample_rate(const fs::path& path) {
  const media::detail::StreamDecoder decoder(path, AVMEDIA_TYPE_AUDIO, media::detail::StreamDecoder::Damage::report);
  const int rate = decoder.codec()->sample_rate;
  if (rate <= 0) throw Error("the audio stream declares no sample rate", path);
  return rate;
}

}  // namespace lipmotion::media
