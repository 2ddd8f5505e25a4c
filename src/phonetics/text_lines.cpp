#include "phonetics/text_lines.hpp"

#include <fmt/format.h>
#include <cstdint>
#include <cstring>

#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::phonetics {
namespace {

std::size_t line_of(std::string_view text, std::size_t offset) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < offset; ++i) line += text[i] == '\n';
  return line;
}

// Length of the valid UTF-8 sequence starting at text[i], or 0 when it is not one.
std::size_t utf8_sequence_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  if (lead < 0x80) return 1;
  std::size_t length = 0;
  std::uint32_t code = 0;
  if ((lead & 0xE0) == 0xC0)
    length = 2, code = lead & 0x1F;
  else if ((lead & 0xF0) == 0xE0)
    length = 3, code = lead & 0x0F;
  else if ((lead & 0xF8) == 0xF0)
    length = 4, code = lead & 0x07;
  else
    return 0;
  if (i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3F);
  }
  // Overlong forms, surrogates and values beyond Unicode are not UTF-8.
  static constexpr std::uint32_t kSmallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < kSmallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return 0;
  return length;
}

void append_utf8(std::string& out, std::uint32_t code) {
  if (code < 0x80) {
    out += static_cast<char>(code);
  } else if (code < 0x800) {
    out += static_cast<char>(0xC0 | (code >> 6));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else if (code < 0x10000) {
    out += static_cast<char>(0xE0 | (code >> 12));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (code >> 18));
    out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

std::string utf16_to_utf8(std::string_view bytes, bool big_endian, const std::filesystem::path& file) {
  if (bytes.size() % 2 != 0) throw Error("truncated UTF-16 text (odd number of bytes)", file);
  const auto unit = [&](std::size_t i) -> std::uint32_t {
    const auto a = static_cast<unsigned char>(bytes[i]);
    const auto b = static_cast<unsigned char>(bytes[i + 1]);
    return big_endian ? (a << 8 | b) : (b << 8 | a);
  };
  std::string out;
  out.reserve(bytes.size() / 2);
  for (std::size_t i = 0; i < bytes.size(); i += 2) {
    std::uint32_t code = unit(i);
    if (code >= 0xD800 && code <= 0xDBFF && i + 3 < bytes.size()) {
      const std::uint32_t low = unit(i + 2);
      if (low < 0xDC00 || low > 0xDFFF) throw Error("invalid UTF-16 text (unpaired surrogate)", file);
      code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
      i += 2;
    } else if (code >= 0xD800 && code <= 0xDFFF) {
      throw Error("invalid UTF-16 text (unpaired surrogate)", file);
    }
    append_utf8(out, code);
  }
  return out;
}

}  // namespace

std::string read_text(const std::filesystem::path& file) {
  std::string text = read_file(file);
  if (text.size() >= 2 && text[0] == '\xFF' && text[1] == '\xFE') {
    text = utf16_to_utf8(std::string_view(text).substr(2), false, file);
  } else if (text.size() >= 2 && text[0] == '\xFE' && text[1] == '\xFF') {
    text = utf16_to_utf8(std::string_view(text).substr(2), true, file);
  } else if (text.starts_with("\xEF\xBB\xBF")) {
    text.erase(0, 3);
  }
  if (trim(text).empty()) throw Error("empty file", file);
  for (std::size_t i = 0; i < text.size();) {
    // Most text is ASCII: skip 8 bytes at a time while none has its high bit set or is NUL.
    if (i + 8 <= text.size()) {
      std::uint64_t word;
      std::memcpy(&word, text.data() + i, 8);
      const bool has_zero = ((word - 0x0101010101010101ull) & ~word & 0x8080808080808080ull) != 0;
      if ((word & 0x8080808080808080ull) == 0 && !has_zero) {
        i += 8;
        continue;
      }
    }
    if (text[i] == '\0')
      throw Error(fmt::format("line {}: binary data (NUL byte), expected text", line_of(text, i)), file);
    const std::size_t length = utf8_sequence_length(text, i);
    if (length == 0)
      throw Error(
          fmt::format("line {}: not UTF-8 text (byte 0x{:02X})", line_of(text, i), static_cast<unsigned char>(text[i])),
          file);
    i += length;
  }
  return text;
}

bool LineCursor::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  const std::size_t end = text_.find('\n', pos_);
  const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
  line = text_.substr(pos_, stop - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos_ = stop + 1;
  ++number_;
  return true;
}

std::string LineCursor::where() const { return fmt::format("line {}", number_); }

std::string LineCursor::at(std::string_view message) const { return fmt::format("line {}: {}", number_, message); }

}  // namespace lipmotion::phonetics
