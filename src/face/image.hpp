// 8-bit RGB images: an owning image, a non-owning view of someone else's pixels (a decoded video
// frame), PNG files, and the bilinear sampling the warps use.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "media/video_decoder.hpp"

namespace lipmotion::face {

// Interleaved RGB24, rows `stride` bytes apart.
struct ImageView {
  const std::uint8_t* pixels = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;
  const std::uint8_t* at(int x, int y) const { return pixels + y * stride + 3 * x; }
};

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // rows of width * 3 bytes, no padding

  RgbImage() = default;
  RgbImage(int w, int h, std::uint8_t fill = 0) : width(w), height(h), pixels(std::size_t(w) * h * 3, fill) {}
  static RgbImage copy_of(const ImageView& view);
  ImageView view() const { return {pixels.data(), width, height, std::ptrdiff_t(width) * 3}; }
  std::uint8_t* at(int x, int y) { return pixels.data() + (std::size_t(y) * width + x) * 3; }
  const std::uint8_t* at(int x, int y) const { return pixels.data() + (std::size_t(y) * width + x) * 3; }
  bool empty() const { return pixels.empty(); }
};

inline ImageView view_of(const media::VideoFrame& frame) {
  return {frame.rgb.data(), frame.width, frame.height, std::ptrdiff_t(frame.width) * 3};
}

// PNG or JPEG (by content); Error naming the file when it is not a readable image.
RgbImage read_image(const std::filesystem::path& path);
// PNG, written atomically.
void write_png(const std::filesystem::path& path, const ImageView& image);

// Bilinear sample of the three channels at (x, y) (pixel centres at integer coordinates),
// clamped to the image.
inline void sample_bilinear(const ImageView& image, float x, float y, float* rgb) {
  const float max_x = float(image.width - 1), max_y = float(image.height - 1);
  x = x < 0.f ? 0.f : (x > max_x ? max_x : x);
  y = y < 0.f ? 0.f : (y > max_y ? max_y : y);
  int x0 = int(x), y0 = int(y);
  if (x0 >= image.width - 1) x0 = image.width - 2;
  if (y0 >= image.height - 1) y0 = image.height - 2;
  if (x0 < 0) x0 = 0;
  if (y0 < 0) y0 = 0;
  const float fx = x - float(x0), fy = y - float(y0);
  const std::uint8_t* p00 = image.at(x0, y0);
  const std::uint8_t* p10 = p00 + 3;
  const std::uint8_t* p01 = p00 + image.stride;
  const std::uint8_t* p11 = p01 + 3;
  const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < 3; ++c) rgb[c] = w00 * p00[c] + w10 * p10[c] + w01 * p01[c] + w11 * p11[c];
}

inline std::uint8_t to_byte(float v) { return v <= 0.f ? 0 : (v >= 255.f ? 255 : std::uint8_t(v + 0.5f)); }

}  // namespace lipmotion::face
