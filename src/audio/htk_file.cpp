#include "audio/htk_file.hpp"

#include <bit>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::audio {
namespace {

template <typename T>
void put_big_endian(std::string& out, T value) {
  const auto bits = std::bit_cast<std::make_unsigned_t<T>>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<char>((bits >> (8 * (sizeof(T) - 1 - i))) & 0xff));
}

// Reads big-endian values from a byte string, with an Error naming the file past its end.
class BigEndianReader {
 public:
  BigEndianReader(const std::string& bytes, const std::filesystem::path& path) : bytes_(bytes), path_(path) {}

  template <typename T>
  T next(const char* what) {
    if (position_ + sizeof(T) > bytes_.size()) {
      throw Error("truncated HTK parameter file: it ends inside the " + std::string(what), path_);
    }
    std::make_unsigned_t<T> bits = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bits = static_cast<std::make_unsigned_t<T>>((bits << 8) | static_cast<unsigned char>(bytes_[position_ + i]));
    }
    position_ += sizeof(T);
    return std::bit_cast<T>(bits);
  }
  float next_float(const char* what) { return std::bit_cast<float>(next<std::int32_t>(what)); }
  std::size_t remaining() const { return bytes_.size() - position_; }

 private:
  const std::string& bytes_;
  const std::filesystem::path& path_;
  std::size_t position_ = 0;
};

}  // namespace

void write_htk_parameters(std::ostream& out, const HtkParameters& parameters) {
  if (parameters.kind.has(kCompressed) || parameters.kind.has(kChecksum)) {
    throw Error("writing compressed (_C) or checksummed (_K) HTK files is not supported");
  }
  const FeatureMatrix& x = parameters.features;
  if (x.rows() > std::numeric_limits<std::int32_t>::max() || x.cols() * 4 > std::numeric_limits<std::int16_t>::max()) {
    throw Error("too many frames or values per frame for an HTK parameter file");
  }
  // The whole file in memory, then one write.
  std::string bytes;
  bytes.reserve(12 + static_cast<std::size_t>(x.size()) * 4);
  put_big_endian(bytes, static_cast<std::int32_t>(x.rows()));
  put_big_endian(bytes, parameters.sample_period);
  put_big_endian(bytes, static_cast<std::int16_t>(x.cols() * 4));
  put_big_endian(bytes, static_cast<std::int16_t>(parameters.kind.code()));
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    for (Eigen::Index j = 0; j < x.cols(); ++j)
      put_big_endian(bytes, std::bit_cast<std::int32_t>(static_cast<float>(x(t, j))));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void write_htk_parameters(const std::filesystem::path& path, const HtkParameters& parameters) {
  write_atomically(
      path, [&](std::ostream& out) { write_htk_parameters(out, parameters); }, true);
}

namespace {

HtkParameters parse_htk_parameters(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  BigEndianReader in(bytes, path);
  const std::int32_t frames = in.next<std::int32_t>("header");
  HtkParameters result;
  result.sample_period = in.next<std::int32_t>("header");
  const std::int16_t frame_bytes = in.next<std::int16_t>("header");
  const auto code = static_cast<std::uint16_t>(in.next<std::int16_t>("header"));
  try {
    result.kind = ParameterKind::from_code(code);
  } catch (const Error& e) {
    throw Error(std::string("not an HTK parameter file (") + e.what() + ")", path);
  }
  if (frames < 0 || result.sample_period <= 0 || frame_bytes <= 0) {
    throw Error("not an HTK parameter file (header: " + std::to_string(frames) + " frames, period " +
                    std::to_string(result.sample_period) + ", " + std::to_string(frame_bytes) + " bytes per frame)",
                path);
  }
  const bool compressed = result.kind.has(kCompressed);
  const int value_bytes = compressed ? 2 : 4;
  if (frame_bytes % value_bytes != 0) {
    throw Error("not an HTK parameter file (" + std::to_string(frame_bytes) +
                    " bytes per frame is not a whole number of values)",
                path);
  }
  const int dims = frame_bytes / value_bytes;
  // A compressed file stores its frame count including the 4 frames' worth of scale and offset.
  const std::int64_t stored_frames = compressed ? static_cast<std::int64_t>(frames) - 4 : frames;
  if (stored_frames < 0) throw Error("not an HTK parameter file (a compressed file with fewer than 4 rows)", path);
  const std::size_t needed = static_cast<std::size_t>(stored_frames) * static_cast<std::size_t>(frame_bytes) +
                             (compressed ? 8u * static_cast<std::size_t>(dims) : 0u);
  if (in.remaining() < needed) {
    throw Error("truncated HTK parameter file: the header promises " + std::to_string(stored_frames) + " frames of " +
                    std::to_string(frame_bytes) + " bytes, the file holds " + std::to_string(in.remaining()) +
                    " bytes of data",
                path);
  }

  result.features.resize(stored_frames, dims);
  if (compressed) {
    // HTK: x = (short + B) / A, with the vectors A then B stored first.
    std::vector<double> scale(static_cast<std::size_t>(dims)), offset(static_cast<std::size_t>(dims));
    for (auto& a : scale) a = in.next_float("scale vector");
    for (auto& b : offset) b = in.next_float("offset vector");
    for (Eigen::Index t = 0; t < stored_frames; ++t) {
      for (int j = 0; j < dims; ++j) {
        const auto j_index = static_cast<std::size_t>(j);
        if (scale[j_index] == 0.0) throw Error("corrupt compressed HTK parameter file (a zero scale)", path);
        result.features(t, j) = (in.next<std::int16_t>("data") + offset[j_index]) / scale[j_index];
      }
    }
  } else {
    for (Eigen::Index t = 0; t < stored_frames; ++t) {
      for (int j = 0; j < dims; ++j) result.features(t, j) = in.next_float("data");
    }
  }
  // What may follow is the _K checksum (2 bytes); anything else means the header is wrong.
  const std::size_t trailer = result.kind.has(kChecksum) ? 2 : 0;
  if (in.remaining() != trailer) {
    throw Error("inconsistent HTK parameter file: " + std::to_string(in.remaining()) +
                    " bytes follow the frames the header declares",
                path);
  }
  result.kind.qualifiers &= static_cast<std::uint16_t>(~(kCompressed | kChecksum));
  return result;
}

}  // namespace

HtkParameters read_htk_parameters(const std::filesystem::path& path) {
  return reading(path, [&]() { return parse_htk_parameters(path); });
}

}  // namespace lipmotion::audio
