#include "serve/websocket.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace lipmotion::serve {
namespace {

// A client frame: masked with `mask`, the length in its shortest form unless `length_form`
// forces 126 or 127.
std::string client_frame(std::uint8_t first_byte, const std::string& payload, int length_form = 0,
                         std::array<std::uint8_t, 4> mask = {0x12, 0x34, 0x56, 0x78}) {
  std::string frame;
  frame += static_cast<char>(first_byte);
  const std::size_t n = payload.size();
  if (length_form == 0 && n < 126) {
    frame += static_cast<char>(0x80 | n);
  } else if (length_form == 126 || (length_form == 0 && n < 65536)) {
    frame += static_cast<char>(0x80 | 126);
    frame += static_cast<char>(n >> 8);
    frame += static_cast<char>(n & 0xff);
  } else {
    frame += static_cast<char>(0x80 | 127);
    for (int shift = 56; shift >= 0; shift -= 8) frame += static_cast<char>((std::uint64_t(n) >> shift) & 0xff);
  }
  for (const std::uint8_t m : mask) frame += static_cast<char>(m);
  for (std::size_t k = 0; k < n; ++k) frame += static_cast<char>(payload[k] ^ mask[k % 4]);
  return frame;
}

struct Fed {
  std::vector<WebSocketMessage> messages;
  std::optional<ProtocolViolation> violation;
};

Fed feed(const std::string& bytes, std::size_t limit = 1024, std::size_t piece = 0) {
  WebSocketReader reader(limit);
  Fed fed;
  if (piece == 0) piece = bytes.size();
  for (std::size_t at = 0; at < bytes.size() && !fed.violation; at += piece)
    fed.violation = reader.feed(std::string_view(bytes).substr(at, piece), fed.messages);
  return fed;
}

TEST(WebSocket, AcceptKeyIsTheRfcExample) {
  EXPECT_EQ(websocket_accept("dGhlIHNhbXBsZSBub25jZQ=="), "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
  EXPECT_TRUE(is_websocket_key("dGhlIHNhbXBsZSBub25jZQ=="));
  EXPECT_FALSE(is_websocket_key("dGhlIHNhbXBsZSBub25jZQ"));
  EXPECT_FALSE(is_websocket_key("dGhlIHNhbXBsZSBub25jZ!=="));
  EXPECT_FALSE(is_websocket_key(""));
}

TEST(WebSocket, MaskedMessagesAreReadWholeAndByteByByte) {
  const std::string bytes = client_frame(0x81, "hello") + client_frame(0x82, std::string(300, 'x')) +
                            client_frame(0x01, "frag") + client_frame(0x89, "p") + client_frame(0x80, "mented");
  for (const std::size_t piece : {std::size_t(0), std::size_t(1), std::size_t(7)}) {
    const Fed fed = feed(bytes, 1024, piece);
    ASSERT_FALSE(fed.violation) << fed.violation->reason;
    ASSERT_EQ(fed.messages.size(), 4u);
    EXPECT_EQ(fed.messages[0].opcode, Opcode::text);
    EXPECT_EQ(fed.messages[0].payload, "hello");
    EXPECT_EQ(fed.messages[1].payload, std::string(300, 'x'));
    EXPECT_EQ(fed.messages[2].opcode, Opcode::ping);  // a control frame between fragments
    EXPECT_EQ(fed.messages[3].payload, "fragmented");
  }
}

TEST(WebSocket, MalformedFramesAreRefusedWithTheirReason) {
  struct Case {
    std::string bytes;
    CloseCode code;
    std::string reason_part;
  };
  std::string unmasked = "\x81\x02hi";
  const std::vector<Case> cases = {
      {unmasked, CloseCode::protocol_error, "masked"},
      {client_frame(0xc1, "x"), CloseCode::protocol_error, "reserved"},
      {client_frame(0x83, "x"), CloseCode::protocol_error, "opcode 3"},
      {client_frame(0x0b, "x"), CloseCode::protocol_error, "opcode 11"},
      {client_frame(0x09, "x"), CloseCode::protocol_error, "fragmented control"},
      {client_frame(0x89, std::string(126, 'p')), CloseCode::protocol_error, "125"},
      {client_frame(0x80, "x"), CloseCode::protocol_error, "continuation"},
      {client_frame(0x01, "a") + client_frame(0x81, "b"), CloseCode::protocol_error, "final frame"},
      {client_frame(0x81, "short", 126), CloseCode::protocol_error, "shortest"},
      {client_frame(0x81, std::string(200, 'a'), 127), CloseCode::protocol_error, "shortest"},
      {client_frame(0x81, "\xc3\x28"), CloseCode::invalid_data, "UTF-8"},
      {client_frame(0x81, "\xed\xa0\x80"), CloseCode::invalid_data, "UTF-8"},  // a surrogate
      {client_frame(0x81, "\xc0\xaf"), CloseCode::invalid_data, "UTF-8"},      // overlong
      {client_frame(0x81, "\xe2\x82"), CloseCode::invalid_data, "UTF-8"},      // cut short
      {client_frame(0x88, "\x03"), CloseCode::protocol_error, "one-byte"},
  };
  for (const Case& c : cases) {
    const Fed fed = feed(c.bytes);
    ASSERT_TRUE(fed.violation) << c.reason_part;
    EXPECT_EQ(fed.violation->code, c.code) << fed.violation->reason;
    EXPECT_NE(fed.violation->reason.find(c.reason_part), std::string::npos) << fed.violation->reason;
    EXPECT_LE(fed.violation->reason.size(), 123u);
  }
}

TEST(WebSocket, AMessageOverTheLimitIsRefusedFromItsHeader) {
  // A 2^62-byte frame: refused on its header alone, nothing read or reserved.
  std::string huge = "\x82\xff";
  huge += std::string("\x40\x00\x00\x00\x00\x00\x00\x00", 8);
  huge += std::string("\x01\x02\x03\x04", 4);
  Fed fed = feed(huge);
  ASSERT_TRUE(fed.violation);
  EXPECT_EQ(fed.violation->code, CloseCode::too_big);
  // Fragments that add up past the limit.
  fed = feed(client_frame(0x02, std::string(600, 'a')) + client_frame(0x80, std::string(600, 'b')));
  ASSERT_TRUE(fed.violation);
  EXPECT_EQ(fed.violation->code, CloseCode::too_big);
  EXPECT_NE(fed.violation->reason.find("1024"), std::string::npos);
  // Top bit of a 64-bit length.
  std::string top = "\x82\xff";
  top += std::string("\x80\x00\x00\x00\x00\x00\x00\x01", 8) + std::string(4, '\0');
  fed = feed(top);
  ASSERT_TRUE(fed.violation);
  EXPECT_EQ(fed.violation->code, CloseCode::protocol_error);
}

TEST(WebSocket, AfterAViolationNothingMoreIsRead) {
  WebSocketReader reader(1024);
  std::vector<WebSocketMessage> messages;
  ASSERT_TRUE(reader.feed(std::string_view("\x81\x02hi", 4), messages));
  const std::string good = client_frame(0x81, "ok");
  EXPECT_TRUE(reader.feed(good, messages));
  EXPECT_TRUE(messages.empty());
}

TEST(WebSocket, ServerFramesUseTheShortestLengthAndCloseReasonsFit) {
  EXPECT_EQ(websocket_frame(Opcode::text, "hi"), std::string("\x81\x02hi", 4));
  const std::string mid = websocket_frame(Opcode::binary, std::string(300, 'a'));
  EXPECT_EQ(static_cast<std::uint8_t>(mid[1]), 126);
  EXPECT_EQ(mid.size(), 4u + 300u);
  const std::string big = websocket_frame(Opcode::binary, std::string(70000, 'a'));
  EXPECT_EQ(static_cast<std::uint8_t>(big[1]), 127);
  EXPECT_EQ(big.size(), 10u + 70000u);
  const std::string close = close_frame(CloseCode::policy, std::string(200, 'r'));
  EXPECT_EQ(static_cast<std::uint8_t>(close[1]), 125);  // 2 bytes of code + 123 of reason
  EXPECT_EQ(static_cast<std::uint8_t>(close[2]), 1008 >> 8);
  EXPECT_EQ(static_cast<std::uint8_t>(close[3]), 1008 & 0xff);
  // A reason is cut at a whole character.
  std::string accents;
  for (int k = 0; k < 70; ++k) accents += "\xc3\xa9";
  const std::string cut = close_frame(CloseCode::normal, accents);
  EXPECT_TRUE(is_utf8(std::string_view(cut).substr(4)));
}

}  // namespace
}  // namespace lipmotion::serve
