// Mono audio resampled chunk by chunk as it arrives (a live stream), with libswresample as
// decode_audio() resamples files. Samples are in 16-bit units (AudioClip's convention), the
// output rounded to whole numbers as decode_audio() rounds them.
#pragma once

#include <memory>
#include <span>
#include <vector>

struct SwrContext;

namespace lipmotion::media {

class StreamResampler {
 public:
  // Rates in Hz, 1000 to 768000 (Error otherwise, or when libswresample refuses).
  StreamResampler(int input_rate, int output_rate);
  ~StreamResampler();
  StreamResampler(const StreamResampler&) = delete;
  StreamResampler& operator=(const StreamResampler&) = delete;

  // Replaces `output` with the samples that `input` completes (the resampler holds back the few
  // its filter still needs). Allocates only when a chunk is larger than any before.
  void convert(std::span<const float> input, std::vector<float>& output);
  // End of the input: the samples held back.
  void flush(std::vector<float>& output);

 private:
  void run(const float* input, int count, std::vector<float>& output);
  struct Deleter {
    void operator()(SwrContext* context) const;
  };
  std::unique_ptr<SwrContext, Deleter> context_;
};

}  // namespace lipmotion::media
