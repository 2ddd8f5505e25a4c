#include "serve/websocket.hpp"

#include <nettle/base64.h>
#include <nettle/sha1.h>

#include <algorithm>

#include <fmt/format.h>

namespace lipmotion::serve {
namespace {

constexpr std::string_view kHandshakeGuid = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
constexpr std::size_t kMaxControlPayload = 125;
constexpr std::size_t kMaxCloseReason = 123;

bool is_control(Opcode opcode) { return static_cast<std::uint8_t>(opcode) >= 8; }

bool known_opcode(std::uint8_t code) { return code <= 2 || (code >= 8 && code <= 10); }

ProtocolViolation violation(std::string reason) { return {CloseCode::protocol_error, std::move(reason)}; }

// The bytes of a frame's header once its second byte is known: 2, plus the extended length, plus
// the mask.
std::size_t header_size(std::string_view header) {
  const auto length7 = static_cast<std::uint8_t>(header[1]) & 0x7f;
  const std::size_t extended = length7 == 126 ? 2 : length7 == 127 ? 8 : 0;
  const bool masked = static_cast<std::uint8_t>(header[1]) & 0x80;
  return 2 + extended + (masked ? 4 : 0);
}

}  // namespace

std::string websocket_accept(std::string_view key) {
  sha1_ctx context;
  sha1_init(&context);
  sha1_update(&context, key.size(), reinterpret_cast<const std::uint8_t*>(key.data()));
  sha1_update(&context, kHandshakeGuid.size(), reinterpret_cast<const std::uint8_t*>(kHandshakeGuid.data()));
  std::uint8_t digest[SHA1_DIGEST_SIZE];
  sha1_digest(&context, SHA1_DIGEST_SIZE, digest);
  std::string encoded(BASE64_ENCODE_RAW_LENGTH(SHA1_DIGEST_SIZE), '\0');
  base64_encode_raw(encoded.data(), SHA1_DIGEST_SIZE, digest);
  return encoded;
}

bool is_websocket_key(std::string_view key) {
  constexpr std::string_view kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  if (key.size() != 24 || !key.ends_with("==")) return false;
  return std::all_of(key.begin(), key.begin() + 22,
                     [&](char c) { return kAlphabet.find(c) != std::string_view::npos; });
}

bool is_utf8(std::string_view text) {
  std::size_t k = 0;
  while (k < text.size()) {
    const auto lead = static_cast<std::uint8_t>(text[k]);
    if (lead < 0x80) {
      ++k;
      continue;
    }
    std::size_t extra = 0;
    std::uint32_t code = 0, lowest = 0;
    if ((lead & 0xe0) == 0xc0)
      extra = 1, code = lead & 0x1f, lowest = 0x80;
    else if ((lead & 0xf0) == 0xe0)
      extra = 2, code = lead & 0x0f, lowest = 0x800;
    else if ((lead & 0xf8) == 0xf0)
      extra = 3, code = lead & 0x07, lowest = 0x10000;
    else
      return false;
    if (k + extra >= text.size()) return false;
    for (std::size_t j = 1; j <= extra; ++j) {
      const auto next = static_cast<std::uint8_t>(text[k + j]);
      if ((next & 0xc0) != 0x80) return false;
      code = (code << 6) | (next & 0x3f);
    }
    // Overlong forms, UTF-16 surrogates and code points past Unicode's last are not UTF-8.
    if (code < lowest || (code >= 0xd800 && code <= 0xdfff) || code > 0x10ffff) return false;
    k += extra + 1;
  }
  return true;
}

std::optional<ProtocolViolation> WebSocketReader::feed(std::span<const char> bytes,
                                                       std::vector<WebSocketMessage>& messages) {
  std::size_t at = 0;
  while (!broken_ && at < bytes.size()) {
    if (!in_payload_) {
      header_ += bytes[at++];
      if (header_.size() < 2 || header_.size() < header_size(header_)) continue;
      broken_ = take_header();
      if (broken_ || remaining_ > 0) continue;
      broken_ = finish_frame(messages);
      continue;
    }
    WebSocketMessage& target = is_control(frame_opcode_) ? control_ : data_;
    const auto count = static_cast<std::size_t>(std::min<std::uint64_t>(remaining_, bytes.size() - at));
    for (std::size_t k = 0; k < count; ++k)
      target.payload += static_cast<char>(bytes[at + k] ^ static_cast<char>(mask_[(frame_offset_ + k) % 4]));
    at += count;
    frame_offset_ += count;
    remaining_ -= count;
    if (remaining_ == 0) broken_ = finish_frame(messages);
  }
  return broken_;
}

std::optional<ProtocolViolation> WebSocketReader::take_header() {
  const auto first = static_cast<std::uint8_t>(header_[0]);
  const auto second = static_cast<std::uint8_t>(header_[1]);
  final_ = first & 0x80;
  if (first & 0x70) return violation("reserved bits set (no extension was agreed)");
  const std::uint8_t code = first & 0x0f;
  if (!known_opcode(code)) return violation(fmt::format("unknown opcode {}", code));
  frame_opcode_ = static_cast<Opcode>(code);
  if (!(second & 0x80)) return violation("a client's frames must be masked");
  std::uint64_t length = second & 0x7f;
  std::size_t mask_at = 2;
  if (length == 126) {
    length = (std::uint64_t(std::uint8_t(header_[2])) << 8) | std::uint8_t(header_[3]);
    if (length < 126) return violation("a frame length not in its shortest form");
    mask_at = 4;
  } else if (length == 127) {
    length = 0;
    for (int k = 0; k < 8; ++k) length = (length << 8) | std::uint8_t(header_[2 + k]);
    if (length >> 63) return violation("a frame length with its top bit set");
    if (length < 65536) return violation("a frame length not in its shortest form");
    mask_at = 10;
  }
  for (int k = 0; k < 4; ++k) mask_[k] = static_cast<std::uint8_t>(header_[mask_at + k]);
  header_.clear();
  if (is_control(frame_opcode_)) {
    if (!final_) return violation("a fragmented control frame");
    if (length > kMaxControlPayload) return violation("a control frame longer than 125 bytes");
    control_ = {frame_opcode_, {}};
  } else if (frame_opcode_ == Opcode::continuation) {
    if (!fragmented_) return violation("a continuation frame with no message to continue");
  } else {
    if (fragmented_) return violation("a new message before the last one's final frame");
    data_ = {frame_opcode_, {}};
  }
  if (!is_control(frame_opcode_) && length > max_message_ - std::min<std::uint64_t>(data_.payload.size(), max_message_))
    return ProtocolViolation{CloseCode::too_big, fmt::format("a message over {} bytes", max_message_)};
  if (!is_control(frame_opcode_)) data_.payload.reserve(data_.payload.size() + static_cast<std::size_t>(length));
  remaining_ = length;
  frame_offset_ = 0;
  in_payload_ = length > 0;
  return std::nullopt;
}

std::optional<ProtocolViolation> WebSocketReader::finish_frame(std::vector<WebSocketMessage>& messages) {
  in_payload_ = false;
  if (is_control(frame_opcode_)) {
    if (frame_opcode_ == Opcode::close && control_.payload.size() == 1)
      return violation("a close frame with a one-byte body");
    if (frame_opcode_ == Opcode::close && control_.payload.size() > 2 &&
        !is_utf8(std::string_view(control_.payload).substr(2)))
      return ProtocolViolation{CloseCode::invalid_data, "a close reason that is not UTF-8"};
    messages.push_back(std::move(control_));
    control_ = {};
    return std::nullopt;
  }
  fragmented_ = !final_;
  if (fragmented_) return std::nullopt;
  if (data_.opcode == Opcode::text && !is_utf8(data_.payload))
    return ProtocolViolation{CloseCode::invalid_data, "a text message that is not UTF-8"};
  messages.push_back(std::move(data_));
  data_ = {};
  return std::nullopt;
}

std::string websocket_frame(Opcode opcode, std::string_view payload) {
  std::string frame;
  frame.reserve(payload.size() + 10);
  frame += static_cast<char>(0x80 | static_cast<std::uint8_t>(opcode));
  if (payload.size() < 126) {
    frame += static_cast<char>(payload.size());
  } else if (payload.size() < 65536) {
    frame += static_cast<char>(126);
    frame += static_cast<char>(payload.size() >> 8);
    frame += static_cast<char>(payload.size() & 0xff);
  } else {
    frame += static_cast<char>(127);
    for (int shift = 56; shift >= 0; shift -= 8)
      frame += static_cast<char>((std::uint64_t(payload.size()) >> shift) & 0xff);
  }
  frame += payload;
  return frame;
}

std::string close_frame(CloseCode code, std::string_view reason) {
  std::string body;
  const auto value = static_cast<std::uint16_t>(code);
  body += static_cast<char>(value >> 8);
  body += static_cast<char>(value & 0xff);
  std::size_t cut = std::min(reason.size(), kMaxCloseReason);
  while (cut > 0 && cut < reason.size() && (static_cast<std::uint8_t>(reason[cut]) & 0xc0) == 0x80)
    --cut;  // whole characters
  body += reason.substr(0, cut);
  return websocket_frame(Opcode::close, body);
}

}  // namespace lipmotion::serve
