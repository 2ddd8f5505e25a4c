#include "core/frame_rate.hpp"

#include <cmath>
#include <numeric>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion {
namespace {

// The rates parse() accepts: slower than one frame a second is no video, and the bound keeps the
// frame count of a bounded duration bounded.
constexpr double kMinimum = 1.0, kMaximum = 1000.0;

FrameRate reduced(std::int64_t num, std::int64_t den) {
  const std::int64_t g = std::gcd(num, den);
  return {num / g, den / g};
}

}  // namespace

std::int64_t FrameRate::frame_at(double seconds) const {
  // A tiny tolerance so that t = k/fps, computed in floating point, lands in frame k.
  return static_cast<std::int64_t>(std::floor(seconds * value() + 1e-9));
}

std::int64_t FrameRate::frames_in(double seconds) const {
  return static_cast<std::int64_t>(std::ceil(seconds * value() - 1e-9));
}

FrameRate FrameRate::parse(std::string_view text) {
  const std::string_view t = trim(text);
  const auto bad = [&]() {
    return UsageError("invalid frame rate '" + shorten(text) + "' (expected e.g. 25, 30000/1001 or 29.97, from " +
                      std::to_string(int(kMinimum)) + " to " + std::to_string(int(kMaximum)) + " frames a second)");
  };
  if (const auto slash = t.find('/'); slash != std::string_view::npos) {
    const auto num = parse_integer(t.substr(0, slash));
    const auto den = parse_integer(t.substr(slash + 1));
    if (!num || !den || *num <= 0 || *den <= 0 || *num > 1000000000 || *den > 1000000000) throw bad();
    const FrameRate r = reduced(*num, *den);
    if (r.value() < kMinimum || r.value() > kMaximum) throw bad();
    return r;
  }
  const auto v = parse_number(t);
  if (!v || !(*v >= kMinimum) || *v > kMaximum) throw bad();
  for (const double ntsc : {23.976, 29.97, 59.94}) {
    if (std::abs(*v - ntsc) < 0.006)
      return {static_cast<std::int64_t>(std::lround(ntsc * 1001.0 / 1000.0)) * 1000, 1001};
  }
  // Exact decimal: up to 6 fractional digits.
  const std::int64_t scaled = std::llround(*v * 1e6);
  if (std::abs(static_cast<double>(scaled) - *v * 1e6) > 1e-3) throw bad();
  return reduced(scaled, 1000000);
}

std::string FrameRate::to_string() const {
  if (den == 1) return std::to_string(num);
  return std::to_string(num) + "/" + std::to_string(den);
}

}  // namespace lipmotion
