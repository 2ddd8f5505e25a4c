#include "audio/real_fft.hpp"

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include <fftw3.h>

namespace lipmotion::audio {
namespace {

std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

float* allocate_floats(std::size_t count) {
  auto* p = fftwf_alloc_real(count);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace

void RealFft::Workspace::Free::operator()(float* p) const { fftwf_free(p); }

RealFft::Workspace::Workspace(std::size_t size)
    : input_(allocate_floats(size)), output_(allocate_floats(2 * (size / 2 + 1))) {}

RealFft::RealFft(std::size_t size) : size_(size) {
  if (size < 2) throw std::invalid_argument("RealFft: size must be at least 2");
  const Workspace buffers(size);
  const std::lock_guard lock(planner_mutex());
  fftwf_plan plan = fftwf_plan_dft_r2c_1d(static_cast<int>(size), buffers.input(),
                                          reinterpret_cast<fftwf_complex*>(buffers.output()), FFTW_ESTIMATE);
  if (plan == nullptr) throw std::runtime_error("RealFft: FFTW made no plan");
  plan_ = std::shared_ptr<void>(plan, [](void* p) {
    const std::lock_guard destroy_lock(planner_mutex());
    fftwf_destroy_plan(static_cast<fftwf_plan>(p));
  });
}

void RealFft::power_spectrum(std::span<const float> input, std::span<float> power, Workspace& workspace) const {
  std::copy_n(input.begin(), size_, workspace.input());
  fftwf_execute_dft_r2c(static_cast<fftwf_plan>(plan_.get()), workspace.input(),
                        reinterpret_cast<fftwf_complex*>(workspace.output()));
  const float* out = workspace.output();
  for (std::size_t k = 0; k <= size_ / 2; ++k) power[k] = out[2 * k] * out[2 * k] + out[2 * k + 1] * out[2 * k + 1];
}

}  // namespace lipmotion::audio
