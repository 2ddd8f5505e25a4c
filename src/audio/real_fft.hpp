// The power spectrum of a real frame, |X_k|^2 with X_k = sum_n x_n exp(-2 pi i k n / N), by FFTW's
// real-to-complex transform in single precision (faster and closer to the exact DFT than the
// radix-2 transform lipmotion had: bench/bench_audio.cpp's power_spectrum_512*). The plan is made
// once, with FFTW_ESTIMATE so that it, and with it every feature's bits, does not depend on timing;
// the buffers live in a Workspace so that one RealFft serves many threads (FFTW's new-array execute
// is thread-safe; its planner is not, so planning is serialised).
#pragma once

#include <cstddef>
#include <memory>
#include <span>

namespace lipmotion::audio {

class RealFft {
 public:
  // The transform's input and output, aligned as FFTW plans them.
  class Workspace {
   public:
    Workspace() = default;
    explicit Workspace(std::size_t size);
    float* input() const { return input_.get(); }
    float* output() const { return output_.get(); }  // (re, im) pairs, size / 2 + 1 of them

   private:
    struct Free {
      void operator()(float* p) const;
    };
    std::unique_ptr<float[], Free> input_, output_;
  };

  // `size`: the frame's length, at least 2.
  explicit RealFft(std::size_t size);

  std::size_t size() const { return size_; }
  Workspace make_workspace() const { return Workspace(size_); }

  // power[k] = |X_k|^2 for k = 0 ... size/2, where X is the DFT of `input` (size() samples).
  void power_spectrum(std::span<const float> input, std::span<float> power, Workspace& workspace) const;

 private:
  std::size_t size_;
  std::shared_ptr<void> plan_;  // an fftwf_plan, shared by copies (a plan is never changed after planning)
};

}  // namespace lipmotion::audio
