#include "core/limits.hpp"

#include <cmath>
#include <fstream>
#include <new>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion {

std::string read_file_at_most(const std::filesystem::path& path, std::size_t max_bytes) {
  require_readable_file(path);
  std::ifstream in(path, std::ios::binary);
  const auto too_long = [&]() {
    return Error(fmt::format("longer than {} MB, the limit for this kind of file (docs/LIMITS.md)", max_bytes >> 20),
                 path);
  };
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::is_regular_file(path, ec) ? std::filesystem::file_size(path, ec) : 0;
  if (ec) throw Error("cannot read the file's size: " + ec.message(), path);
  if (size > max_bytes) throw too_long();
  std::string content;
  content.reserve(static_cast<std::size_t>(size));
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const auto got = static_cast<std::size_t>(in.gcount());
    if (content.size() + got > max_bytes) throw too_long();  // a pipe, or a file that grew
    content.append(buffer, got);
  }
  if (in.bad()) throw Error("read failed", path);
  return content;
}

std::string shorten(std::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return std::string(text);
  std::size_t cut = max_bytes;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "\u2026";
}

void rethrow_naming(const std::filesystem::path& file) {
  // Long enough for any message of lipmotion's own, short enough to stop one that quotes its input.
  constexpr std::size_t kLongest = 400;
  try {
    throw;
  } catch (const Error& e) {
    if (!e.file().empty()) throw;
    throw Error(shorten(describe(e), kLongest), file);
  } catch (const std::bad_alloc&) {
    throw Error("out of memory while reading it (is it far larger than such files are?)", file);
  } catch (const std::exception& e) {
    throw Error(shorten(describe(e), kLongest), file);
  }
}

void check_max_duration_option(double max_seconds) {
  if (!std::isfinite(max_seconds) || !(max_seconds > 0))
    throw UsageError("--max-duration must be a positive number of seconds");
}

void check_duration(double seconds, double max_seconds, const std::filesystem::path& source) {
  if (!(seconds <= max_seconds))
    throw Error(fmt::format("lasts {:.0f} s, more than the {:.0f} s allowed (--max-duration raises the limit)", seconds,
                            max_seconds),
                source);
}

bool read_bounded_line(std::istream& in, std::string& line, std::string_view source, std::size_t max_bytes) {
  line.clear();
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr || !in.good()) return false;
  for (;;) {
    const int c = buffer->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return !line.empty();
    }
    if (c == '\n') return true;
    if (line.size() >= max_bytes)
      throw Error(fmt::format("a line longer than {} bytes (is this text?)", max_bytes), std::string(source));
    line.push_back(static_cast<char>(c));
  }
}

}  // namespace lipmotion
