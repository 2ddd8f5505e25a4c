#include "media/audio_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswresample/swresample.h>
}

#include "core/error.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion {
namespace fs = std::filesystem;
using media_detail::ffmpeg_error_text;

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
void append_resampled(SwrContext* resampler, const AVFrame* frame, std::vector<float>& samples,
                      const fs::path& path) {
  const int input_count = frame ? frame->nb_samples : 0;
  const int capacity = swr_get_out_samples(resampler, input_count);
  if (capacity <= 0) return;
  const std::size_t old_size = samples.size();
  samples.resize(old_size + static_cast<std::size_t>(capacity));
  auto* output = reinterpret_cast<std::uint8_t*>(samples.data() + old_size);
  const int produced = swr_convert(resampler, &output, capacity,
                                   frame ? const_cast<const std::uint8_t**>(frame->extended_data) : nullptr,
                                   input_count);
  if (produced < 0) throw Error("resampling failed (" + ffmpeg_error_text(produced) + ")", path);
  samples.resize(old_size + static_cast<std::size_t>(produced));
}

}  // namespace

AudioClip decode_audio(const fs::path& path, int sample_rate) {
  if (sample_rate <= 0) throw UsageError("the sample rate must be positive, not " + std::to_string(sample_rate));
  // A damaged audio frame is an error, not a gap: the MFCC and the alignment would silently shift.
  media_detail::StreamDecoder decoder(path, AVMEDIA_TYPE_AUDIO, media_detail::StreamDecoder::Damage::report);
  AudioClip clip;
  clip.sample_rate = sample_rate;
  clip.source_sample_rate = decoder.codec()->sample_rate;
  clip.source_channels = decoder.codec()->ch_layout.nb_channels;

  media_detail::FramePtr frame = media_detail::allocate_frame();
  ResamplerPtr resampler;
  int resampler_rate = 0;
  int resampler_channels = 0;
  int resampler_format = -1;
  std::int64_t decoded_input_samples = 0;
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
    append_resampled(resampler.get(), frame.get(), clip.samples, path);
    av_frame_unref(frame.get());
  }
  if (resampler) append_resampled(resampler.get(), nullptr, clip.samples, path);
  if (clip.samples.empty()) throw Error("no audio samples in this file", path);

  // Containers that declare their length (wav, flac) reveal a cut file: fewer samples than declared.
  const double declared = decoder.declared_duration();
  const double decoded = static_cast<double>(decoded_input_samples) / clip.source_sample_rate;
  if (decoder.format()->duration_estimation_method == AVFMT_DURATION_FROM_STREAM && declared > 0 &&
      decoded + std::max(0.02, 0.001 * declared) < declared) {
    throw Error("truncated audio: the file declares " + std::to_string(declared) + " s but holds " +
                    std::to_string(decoded) + " s",
                path);
  }

  for (float& sample : clip.samples) sample = std::clamp(std::nearbyint(sample * 32768.0f), -32768.0f, 32767.0f);
  return clip;
}

int audio_sample_rate(const fs::path& path) {
  const media_detail::StreamDecoder decoder(path, AVMEDIA_TYPE_AUDIO, media_detail::StreamDecoder::Damage::report);
  const int rate = decoder.codec()->sample_rate;
  if (rate <= 0) throw Error("the audio stream declares no sample rate", path);
  return rate;
}

}  // namespace lipmotion
