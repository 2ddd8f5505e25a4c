#include "media_test_files.hpp"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::testing {
namespace fs = std::filesystem;

namespace {

void put_le(std::ofstream& out, std::uint32_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.put(static_cast<char>((value >> (8 * i)) & 0xff));
}

}  // namespace

void write_pcm_wav(const fs::path& path, int sample_rate, int channels, const std::vector<std::int16_t>& interleaved,
                   long declared_frames) {
  const std::uint32_t frames = declared_frames >= 0 ? static_cast<std::uint32_t>(declared_frames)
                                                    : static_cast<std::uint32_t>(interleaved.size() / channels);
  const std::uint32_t data_bytes = frames * static_cast<std::uint32_t>(channels) * 2;
  std::ofstream out(path, std::ios::binary);
  out.write("RIFF", 4);
  put_le(out, 36 + data_bytes, 4);
  out.write("WAVEfmt ", 8);
  put_le(out, 16, 4);
  put_le(out, 1, 2);  // PCM
  put_le(out, static_cast<std::uint32_t>(channels), 2);
  put_le(out, static_cast<std::uint32_t>(sample_rate), 4);
  put_le(out, static_cast<std::uint32_t>(sample_rate * channels * 2), 4);
  put_le(out, static_cast<std::uint32_t>(channels * 2), 2);
  put_le(out, 16, 2);
  out.write("data", 4);
  put_le(out, data_bytes, 4);
  for (std::int16_t sample : interleaved) put_le(out, static_cast<std::uint16_t>(sample), 2);
}

bool run_ffmpeg(const std::string& arguments) {
  return std::system(("ffmpeg -nostdin -hide_banner -loglevel error -y " + arguments).c_str()) == 0;
}

bool transcode(const fs::path& source, const std::string& options, const fs::path& target) {
  return run_ffmpeg("-i " + source.string() + " " + options + " " + target.string());
}

void write_prefix(const fs::path& source, const fs::path& target, std::size_t bytes) {
  std::ifstream in(source, std::ios::binary);
  std::string content(bytes, '\0');
  in.read(content.data(), static_cast<std::streamsize>(bytes));
  content.resize(static_cast<std::size_t>(in.gcount()));
  write_bytes(target, content);
}

void write_cut(const fs::path& source, const fs::path& target, double fraction) {
  write_prefix(source, target, static_cast<std::size_t>(static_cast<double>(fs::file_size(source)) * fraction));
}

std::string ffmpeg_first_frame(const fs::path& video, const fs::path& raw) {
  if (!transcode(video, "-frames:v 1 -f rawvideo -pix_fmt rgb24", raw)) return {};
  std::ifstream in(raw, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string random_bytes(std::size_t count, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string bytes(count, '\0');
  for (char& c : bytes) c = static_cast<char>(byte(generator));
  return bytes;
}

std::string error_about(const fs::path& path, const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path);
    return e.what();
  }
  ADD_FAILURE() << "no error about " << path;
  return {};
}

}  // namespace lipmotion::testing
