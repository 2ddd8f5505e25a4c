#include "face/image.hpp"

#include <array>
#include <cstring>

#include <dlib/image_io.h>
#include <zlib.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::face {

RgbImage RgbImage::copy_of(const ImageView& view) {
  RgbImage image(view.width, view.height);
  for (int y = 0; y < view.height; ++y) std::memcpy(image.at(0, y), view.at(0, y), std::size_t(view.width) * 3);
  return image;
}

RgbImage read_image(const std::filesystem::path& path) {
  require_readable_file(path);
  dlib::array2d<dlib::rgb_pixel> loaded;
  try {
    dlib::load_image(loaded, path.string());
  } catch (const std::exception& e) {
    throw Error(std::string("not a readable image (") + e.what() + ")", path);
  }
  if (loaded.nc() == 0 || loaded.nr() == 0) throw Error("empty image", path);
  RgbImage image(int(loaded.nc()), int(loaded.nr()));
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const auto& p = loaded[y][x];
      std::uint8_t* out = image.at(x, y);
      out[0] = p.red;
      out[1] = p.green;
      out[2] = p.blue;
    }
  return image;
}

namespace {

void put_u32(std::string& out, std::uint32_t v) {
  const char bytes[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  out.append(bytes, 4);
}

void put_chunk(std::string& out, const char* type, const std::string& data) {
  put_u32(out, std::uint32_t(data.size()));
  const std::size_t start = out.size();
  out.append(type, 4);
  out += data;
  const auto crc = crc32(0, reinterpret_cast<const Bytef*>(out.data() + start), uInt(out.size() - start));
  put_u32(out, std::uint32_t(crc));
}

}  // namespace

void write_png(const std::filesystem::path& path, const ImageView& image) {
  // Each row is filtered with "Sub" (difference to the pixel on the left), which makes photos
  // compress well without the cost of choosing a filter per row. zlib's fastest level: annotation
  // writes hundreds of (720p) frames, and the default level costs several times as long for files
  // only a little smaller.
  const std::size_t row_bytes = std::size_t(image.width) * 3;
  std::string raw;
  raw.resize((row_bytes + 1) * std::size_t(image.height));
  for (int y = 0; y < image.height; ++y) {
    char* row = raw.data() + (row_bytes + 1) * std::size_t(y);
    row[0] = 1;
    const std::uint8_t* src = image.at(0, y);
    for (std::size_t i = 0; i < row_bytes; ++i) row[1 + i] = char(i < 3 ? src[i] : std::uint8_t(src[i] - src[i - 3]));
  }
  uLongf packed_size = compressBound(uLong(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                uLong(raw.size()), Z_BEST_SPEED) != Z_OK)
    throw Error("cannot compress the PNG image", path);
  packed.resize(packed_size);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  put_u32(header, std::uint32_t(image.width));
  put_u32(header, std::uint32_t(image.height));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, no filter set, no interlace
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", packed);
  put_chunk(png, "IEND", {});
  write_atomically(
      path, [&](std::ostream& out) { out.write(png.data(), std::streamsize(png.size())); }, true);
}

}  // namespace lipmotion::face
