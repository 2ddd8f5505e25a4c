// A frame rate as an exact rational (25/1, 30000/1001), never a rounded float, so that frame
// times and frame counts agree with the container's over any length.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace lipmotion {

struct FrameRate {
  std::int64_t num = 25;
  std::int64_t den = 1;

  double value() const { return static_cast<double>(num) / static_cast<double>(den); }
  // Start time of frame `index`, in seconds.
  double frame_time(std::int64_t index) const {
    return static_cast<double>(index) * static_cast<double>(den) / static_cast<double>(num);
  }
  double frame_duration() const { return static_cast<double>(den) / static_cast<double>(num); }
  // The frame whose interval [t, t + 1/fps) contains `seconds`.
  std::int64_t frame_at(double seconds) const;
  // Number of whole frames that start before `seconds`.
  std::int64_t frames_in(double seconds) const;

  // "25", "30000/1001", "29.97" (read as the NTSC rate 30000/1001, as are 23.976 and 59.94).
  static FrameRate parse(std::string_view text);
  std::string to_string() const;  // "25" or "30000/1001"

  friend bool operator==(const FrameRate& a, const FrameRate& b) { return a.num * b.den == b.num * a.den; }
};

}  // namespace lipmotion
