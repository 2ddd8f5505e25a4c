// The WebSocket protocol (RFC 6455) as the server speaks it over a connection that libmicrohttpd
// has handed over after the upgrade: the handshake's accept key, a strict incremental reader of
// the visitor's frames with a bound on a message's size, and the server's own frames. The reader
// refuses anything the RFC does not allow a client to send (unmasked frames, reserved bits without
// an extension, unknown opcodes, fragmented or long control frames, lengths not in their shortest
// form, a continuation out of place, text that is not UTF-8) with the close code and reason to
// send back; a message over the limit is refused from its header, before its payload is read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion::serve {

// Sec-WebSocket-Accept for a Sec-WebSocket-Key: base64(SHA-1(key + the RFC's GUID)).
std::string websocket_accept(std::string_view key);
// A Sec-WebSocket-Key is the base64 form of 16 bytes (24 characters, "==" at the end).
bool is_websocket_key(std::string_view key);

enum class Opcode : std::uint8_t { continuation = 0, text = 1, binary = 2, close = 8, ping = 9, pong = 10 };

// RFC 6455 section 7.4.1.
enum class CloseCode : std::uint16_t {
  normal = 1000,
  going_away = 1001,
  protocol_error = 1002,
  unsupported = 1003,
  invalid_data = 1007,
  policy = 1008,
  too_big = 1009,
  try_again_later = 1013,
};

struct WebSocketMessage {
  Opcode opcode = Opcode::text;  // text, binary, close, ping or pong (fragments joined)
  std::string payload;
};

struct ProtocolViolation {
  CloseCode code = CloseCode::protocol_error;
  std::string reason;  // at most 123 bytes: it goes into a close frame
};

bool is_utf8(std::string_view text);

class WebSocketReader {
 public:
  explicit WebSocketReader(std::size_t max_message_bytes) : max_message_(max_message_bytes) {}

  // Takes the next bytes from the visitor and appends each message they complete to `messages`.
  // A violation ends the stream: the connection is to be closed with it, and later calls add
  // nothing and return it again.
  std::optional<ProtocolViolation> feed(std::span<const char> bytes, std::vector<WebSocketMessage>& messages);

 private:
  std::optional<ProtocolViolation> take_header();
  std::optional<ProtocolViolation> finish_frame(std::vector<WebSocketMessage>& messages);

  const std::size_t max_message_;
  std::optional<ProtocolViolation> broken_;
  std::string header_;  // the frame header read so far (at most 14 bytes)
  bool in_payload_ = false;
  bool final_ = false;
  Opcode frame_opcode_ = Opcode::text;
  std::uint64_t remaining_ = 0;  // payload bytes of the frame still to come
  std::uint64_t frame_offset_ = 0;
  std::uint8_t mask_[4] = {};
  bool fragmented_ = false;  // a data message is under way across frames
  WebSocketMessage data_;    // the data message being read
  WebSocketMessage control_;
};

// A server frame (unmasked, final) holding the whole payload.
std::string websocket_frame(Opcode opcode, std::string_view payload);
// A close frame with its code and reason (cut to the 123 bytes a control frame allows).
std::string close_frame(CloseCode code, std::string_view reason);

}  // namespace lipmotion::serve
