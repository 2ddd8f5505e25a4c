#include "media/checksum.hpp"

#include <array>
#include <cstdint>
#include <fstream>
#include <memory>

#include <fmt/format.h>

extern "C" {
#include <libavutil/mem.h>
#include <libavutil/sha.h>
}

#include "core/error.hpp"

namespace lipmotion::media {

std::string sha256_of_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read the file", path);
  const std::unique_ptr<AVSHA, decltype(&av_free)> sha(av_sha_alloc(), &av_free);
  if (!sha || av_sha_init(sha.get(), 256) < 0) throw Error("cannot start a SHA-256 checksum", path);
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), buffer.size());
    av_sha_update(sha.get(), reinterpret_cast<const std::uint8_t*>(buffer.data()),
                  static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw Error("read error", path);
  std::array<std::uint8_t, 32> digest{};
  av_sha_final(sha.get(), digest.data());
  std::string hex;
  hex.reserve(64);
  for (const std::uint8_t byte : digest) hex += fmt::format("{:02x}", byte);
  return hex;
}

}  // namespace lipmotion::media
