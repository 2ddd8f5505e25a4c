// The power spectrum of a real frame by a radix-2 FFT: the N real samples are packed into N/2
// complex ones, transformed in split (separate real and imaginary arrays) form so that the
// butterflies of each stage are contiguous and vectorise, then unpacked. Tables are computed once;
// the scratch space lives in a Workspace so that one RealFft serves many threads.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace lipmotion {

class RealFft {
 public:
  struct Workspace {
    std::vector<float> re;
    std::vector<float> im;
  };

  // `size` must be a power of two, at least 4.
  explicit RealFft(std::size_t size);

  std::size_t size() const { return size_; }
  Workspace make_workspace() const;

  // power[k] = |X_k|^2 for k = 0 ... size/2, where X is the DFT of `input` (size() samples).
  void power_spectrum(std::span<const float> input, std::span<float> power, Workspace& workspace) const;

 private:
  std::size_t size_;
  std::size_t half_;
  std::vector<std::size_t> bit_reversed_;  // of the half-size complex transform
  // Twiddles of every stage, stage after stage: for the stage of span 2h, cos and sin of -pi j/h.
  std::vector<float> stage_cos_;
  std::vector<float> stage_sin_;
  // exp(-2 pi i k / size) for unpacking the half-size transform.
  std::vector<float> unpack_cos_;
  std::vector<float> unpack_sin_;
};

}  // namespace lipmotion
