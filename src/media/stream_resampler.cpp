#include "media/stream_resampler.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

extern "C" {
#include <libavutil/channel_layout.h>
#include <libswresample/swresample.h>
}

#include "core/error.hpp"
#include "media/ffmpeg_input.hpp"

namespace lipmotion::media {

void StreamResampler::Deleter::operator()(SwrContext* context) const { swr_free(&context); }

StreamResampler::StreamResampler(int input_rate, int output_rate) {
  for (const int rate : {input_rate, output_rate})
    if (rate < 1000 || rate > 768000)
      throw Error("cannot resample at " + std::to_string(rate) + " Hz (1000 to 768000 Hz)");
  AVChannelLayout mono = AV_CHANNEL_LAYOUT_MONO;  // not const: FFmpeg 5.1 takes a mutable pointer
  SwrContext* raw = nullptr;
  int status = swr_alloc_set_opts2(&raw, &mono, AV_SAMPLE_FMT_FLT, output_rate, &mono, AV_SAMPLE_FMT_FLT, input_rate, 0,
                                   nullptr);
  context_.reset(raw);
  if (status >= 0) status = swr_init(context_.get());
  if (status < 0) throw Error("cannot set up resampling (" + media::detail::ffmpeg_error_text(status) + ")");
}

StreamResampler::~StreamResampler() = default;

void StreamResampler::run(const float* input, int count, std::vector<float>& output) {
  const int capacity = swr_get_out_samples(context_.get(), count);
  output.resize(static_cast<std::size_t>(std::max(capacity, 0)));
  if (capacity <= 0) return;
  auto* out = reinterpret_cast<std::uint8_t*>(output.data());
  const auto* in = reinterpret_cast<const std::uint8_t*>(input);
  const int produced = swr_convert(context_.get(), &out, capacity, input != nullptr ? &in : nullptr, count);
  if (produced < 0) throw Error("resampling failed (" + media::detail::ffmpeg_error_text(produced) + ")");
  output.resize(static_cast<std::size_t>(produced));
  for (float& sample : output) sample = std::clamp(std::nearbyint(sample), -32768.0f, 32767.0f);
}

void StreamResampler::convert(std::span<const float> input, std::vector<float>& output) {
  run(input.data(), static_cast<int>(input.size()), output);
}

void StreamResampler::flush(std::vector<float>& output) { run(nullptr, 0, output); }

}  // namespace lipmotion::media
