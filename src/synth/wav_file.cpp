#include "synth/wav_file.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <ostream>
#include <string>

#include <sndfile.h>

#include "core/error.hpp"

namespace lipmotion::synth {
namespace {

// libsndfile writes into memory through its virtual I/O (it seeks back to fill in the header's
// sizes, which an output stream need not allow); the bytes then go to the stream in one write.
struct MemoryFile {
  std::string bytes;
  sf_count_t position = 0;
};

sf_count_t memory_length(void* user) { return static_cast<sf_count_t>(static_cast<MemoryFile*>(user)->bytes.size()); }

sf_count_t memory_seek(sf_count_t offset, int whence, void* user) {
  auto* file = static_cast<MemoryFile*>(user);
  const sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? file->position : memory_length(user);
  file->position = std::max<sf_count_t>(0, base + offset);
  return file->position;
}

sf_count_t memory_read(void* destination, sf_count_t count, void* user) {
  auto* file = static_cast<MemoryFile*>(user);
  const sf_count_t available = std::max<sf_count_t>(0, memory_length(user) - file->position);
  const sf_count_t n = std::min(count, available);
  std::memcpy(destination, file->bytes.data() + file->position, static_cast<std::size_t>(n));
  file->position += n;
  return n;
}

sf_count_t memory_write(const void* source, sf_count_t count, void* user) {
  auto* file = static_cast<MemoryFile*>(user);
  const auto end = static_cast<std::size_t>(file->position + count);
  if (end > file->bytes.size()) file->bytes.resize(end);
  std::memcpy(file->bytes.data() + file->position, source, static_cast<std::size_t>(count));
  file->position += count;
  return count;
}

sf_count_t memory_tell(void* user) { return static_cast<MemoryFile*>(user)->position; }

}  // namespace

void write_wav(std::ostream& out, std::span<const std::int16_t> samples, int sample_rate) {
  constexpr std::uint64_t kHeaderAfterSize = 36;  // RIFF size counts from "WAVE" to the end
  const std::uint64_t data_bytes = static_cast<std::uint64_t>(samples.size()) * sizeof(std::int16_t);
  if (data_bytes + kHeaderAfterSize > std::numeric_limits<std::uint32_t>::max())
    throw Error("the speech is too long for a WAV file (over 4 GiB of samples)");
  SF_INFO info{};
  info.samplerate = sample_rate;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SF_VIRTUAL_IO io{memory_length, memory_seek, memory_read, memory_write, memory_tell};
  MemoryFile file;
  file.bytes.reserve(static_cast<std::size_t>(data_bytes + kHeaderAfterSize + 8));
  std::unique_ptr<SNDFILE, decltype(&sf_close)> wav(sf_open_virtual(&io, SFM_WRITE, &info, &file), sf_close);
  if (!wav) throw Error(std::string("cannot write WAV: ") + sf_strerror(nullptr));
  const auto count = static_cast<sf_count_t>(samples.size());
  if (sf_write_short(wav.get(), samples.data(), count) != count)
    throw Error(std::string("cannot write WAV: ") + sf_strerror(wav.get()));
  if (sf_close(wav.release()) != 0) throw Error("cannot write WAV: libsndfile could not finish the file");
  out.write(file.bytes.data(), static_cast<std::streamsize>(file.bytes.size()));
}

}  // namespace lipmotion::synth
