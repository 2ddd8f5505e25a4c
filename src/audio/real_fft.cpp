#include "audio/real_fft.hpp"

#include <bit>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace lipmotion {

RealFft::RealFft(std::size_t size) : size_(size), half_(size / 2) {
  if (size < 4 || !std::has_single_bit(size)) throw std::invalid_argument("RealFft: size must be a power of two >= 4");
  const int bits = std::countr_zero(half_);
  bit_reversed_.resize(half_);
  for (std::size_t i = 0; i < half_; ++i) {
    std::size_t r = 0;
    for (int b = 0; b < bits; ++b) r |= ((i >> b) & 1u) << (bits - 1 - b);
    bit_reversed_[i] = r;
  }
  for (std::size_t h = 1; h < half_; h *= 2) {
    for (std::size_t j = 0; j < h; ++j) {
      const double angle = -std::numbers::pi * static_cast<double>(j) / static_cast<double>(h);
      stage_cos_.push_back(static_cast<float>(std::cos(angle)));
      stage_sin_.push_back(static_cast<float>(std::sin(angle)));
    }
  }
  unpack_cos_.resize(half_ + 1);
  unpack_sin_.resize(half_ + 1);
  for (std::size_t k = 0; k <= half_; ++k) {
    const double angle = -2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(size_);
    unpack_cos_[k] = static_cast<float>(std::cos(angle));
    unpack_sin_[k] = static_cast<float>(std::sin(angle));
  }
}

RealFft::Workspace RealFft::make_workspace() const {
  return Workspace{std::vector<float>(half_ + 1), std::vector<float>(half_ + 1)};
}

void RealFft::power_spectrum(std::span<const float> input, std::span<float> power, Workspace& workspace) const {
  float* __restrict re = workspace.re.data();
  float* __restrict im = workspace.im.data();
  // z_n = x_{2n} + i x_{2n+1}, stored in bit-reversed order for the in-place iterative transform.
  for (std::size_t n = 0; n < half_; ++n) {
    re[bit_reversed_[n]] = input[2 * n];
    im[bit_reversed_[n]] = input[2 * n + 1];
  }
  const float* __restrict cos_table = stage_cos_.data();
  const float* __restrict sin_table = stage_sin_.data();
  std::size_t h = 1;
  if (half_ >= 4) {
    // The first two stages as one radix-4 pass: their twiddles are 1 and -i, so no multiplies.
    for (std::size_t q = 0; q < half_; q += 4) {
      const float r0 = re[q] + re[q + 1], r1 = re[q] - re[q + 1], r2 = re[q + 2] + re[q + 3], r3 = re[q + 2] - re[q + 3];
      const float i0 = im[q] + im[q + 1], i1 = im[q] - im[q + 1], i2 = im[q + 2] + im[q + 3], i3 = im[q + 2] - im[q + 3];
      re[q] = r0 + r2;
      im[q] = i0 + i2;
      re[q + 2] = r0 - r2;
      im[q + 2] = i0 - i2;
      re[q + 1] = r1 + i3;  // (r1, i1) + (r3, i3) x (-i)
      im[q + 1] = i1 - r3;
      re[q + 3] = r1 - i3;
      im[q + 3] = i1 + r3;
    }
    h = 4;
    cos_table += 3;
    sin_table += 3;
  }
  for (; h < half_; h *= 2) {
    for (std::size_t start = 0; start < half_; start += 2 * h) {
      float* __restrict a_re = re + start;
      float* __restrict a_im = im + start;
      float* __restrict b_re = re + start + h;
      float* __restrict b_im = im + start + h;
      for (std::size_t j = 0; j < h; ++j) {
        const float t_re = b_re[j] * cos_table[j] - b_im[j] * sin_table[j];
        const float t_im = b_re[j] * sin_table[j] + b_im[j] * cos_table[j];
        b_re[j] = a_re[j] - t_re;
        b_im[j] = a_im[j] - t_im;
        a_re[j] += t_re;
        a_im[j] += t_im;
      }
    }
    cos_table += h;
    sin_table += h;
  }
  // Unpack: with Z the transform of z, E_k = (Z_k + conj Z_{M-k}) / 2 is the transform of the even
  // samples, O_k = (Z_k - conj Z_{M-k}) / 2i that of the odd ones, and X_k = E_k + w^k O_k.
  re[half_] = re[0];
  im[half_] = im[0];
  const float* __restrict wc = unpack_cos_.data();
  const float* __restrict ws = unpack_sin_.data();
  float* __restrict out = power.data();
  for (std::size_t k = 0; k <= half_; ++k) {
    const float zr = re[k], zi = im[k];
    const float cr = re[half_ - k], ci = -im[half_ - k];
    const float even_re = 0.5f * (zr + cr), even_im = 0.5f * (zi + ci);
    const float odd_re = 0.5f * (zi - ci), odd_im = -0.5f * (zr - cr);
    const float x_re = even_re + wc[k] * odd_re - ws[k] * odd_im;
    const float x_im = even_im + wc[k] * odd_im + ws[k] * odd_re;
    out[k] = x_re * x_re + x_im * x_im;
  }
}

}  // namespace lipmotion
