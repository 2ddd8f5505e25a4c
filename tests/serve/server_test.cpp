// `lipmotion serve` in a real process, over raw sockets: what it serves and refuses over HTTP,
// the WebSocket handshake and its refusals, broken and oversized frames that close only their own
// connection, the limits on visitors, text and message rate, an upload animated and one refused
// for its size, and 100 connections opened and dropped at random while a visitor talks on.

#include <csignal>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "serve/websocket.hpp"
#include "support/child_process.hpp"
#include "support/loopback_socket.hpp"
#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using serve::CloseCode;
using serve::Opcode;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// A visitor's connection: HTTP requests and WebSocket frames over a LoopbackSocket.
class Client {
 public:
  explicit Client(int port) : socket_(port, 10s) {}
  bool send(std::string_view bytes) { return socket_.send(bytes); }
  std::string read_http() { return socket_.read_response(); }
  std::string get(const std::string& path, const std::string& host = "127.0.0.1") {
    send("GET " + path + " HTTP/1.1\r\nHost: " + host + "\r\n\r\n");
    return read_http();
  }
  // The opening handshake of a WebSocket; the response's head.
  std::string handshake(std::optional<std::string> origin = std::nullopt, const std::string& version = "13") {
    const std::string host = "127.0.0.1:" + std::to_string(socket_.port());
    std::string request =
        "GET /live HTTP/1.1\r\nHost: " + host +
        "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
        "Sec-WebSocket-Version: " +
        version + "\r\n";
    request += "Origin: " + origin.value_or("http://" + host) + "\r\n\r\n";
    send(request);
    return read_http();
  }
  // The next server frame (unmasked): opcode and payload; nullopt at the end of the stream.
  std::optional<serve::WebSocketMessage> frame() {
    if (!socket_.fill(2)) return std::nullopt;
    std::size_t length = static_cast<std::uint8_t>(socket_.buffered()[1]) & 0x7f, header = 2;
    if (length == 126) {
      if (!socket_.fill(4)) return std::nullopt;
      length = (std::size_t(std::uint8_t(socket_.buffered()[2])) << 8) | std::uint8_t(socket_.buffered()[3]);
      header = 4;
    } else if (length == 127) {
      if (!socket_.fill(10)) return std::nullopt;
      length = 0;
      for (int k = 0; k < 8; ++k) length = (length << 8) | std::uint8_t(socket_.buffered()[2 + k]);
      header = 10;
    }
    if (!socket_.fill(header + length)) return std::nullopt;
    const std::string bytes = socket_.take(header + length);
    return serve::WebSocketMessage{static_cast<Opcode>(bytes[0] & 0x0f), bytes.substr(header)};
  }
  // The next text message's JSON (skipping binary frames and pings), or null at a close.
  nlohmann::json next_json(std::optional<serve::WebSocketMessage>* close = nullptr) {
    while (const std::optional<serve::WebSocketMessage> message = frame()) {
      if (message->opcode == Opcode::text) return nlohmann::json::parse(message->payload);
      if (message->opcode == Opcode::close) {
        if (close) *close = message;
        return nullptr;
      }
    }
    return nullptr;
  }
  // The close frame the server ends with (skipping what comes before), or nullopt.
  std::optional<serve::WebSocketMessage> close_frame() {
    while (std::optional<serve::WebSocketMessage> message = frame())
      if (message->opcode == Opcode::close) return message;
    return std::nullopt;
  }
  // A masked client frame.
  bool send_frame(Opcode opcode, const std::string& payload) {
    std::string frame(1, static_cast<char>(0x80 | static_cast<std::uint8_t>(opcode)));
    if (payload.size() < 126) {
      frame += static_cast<char>(0x80 | payload.size());
    } else if (payload.size() < 65536) {
      frame += static_cast<char>(0x80 | 126);
      frame += static_cast<char>(payload.size() >> 8);
      frame += static_cast<char>(payload.size() & 0xff);
    } else {
      frame += static_cast<char>(0x80 | 127);
      for (int shift = 56; shift >= 0; shift -= 8)
        frame += static_cast<char>((std::uint64_t(payload.size()) >> shift) & 0xff);
    }
    const char mask[4] = {0x0f, 0x1e, 0x2d, 0x3c};
    frame.append(mask, 4);
    for (std::size_t k = 0; k < payload.size(); ++k) frame += static_cast<char>(payload[k] ^ mask[k % 4]);
    return send(frame);
  }
  bool closed_within(std::chrono::milliseconds timeout) { return socket_.closed_within(timeout); }

 private:
  LoopbackSocket socket_;
};

std::uint16_t close_code(const serve::WebSocketMessage& close) {
  return close.payload.size() < 2
             ? 0
             : static_cast<std::uint16_t>((std::uint8_t(close.payload[0]) << 8) | std::uint8_t(close.payload[1]));
}

class ServeServer : public TempDirTest {
 protected:
  int start_server(const std::vector<std::string>& options = {}) {
    std::vector<std::string> argv = {lipmotion_binary().string(), "serve", "--port", "0"};
    argv.insert(argv.end(), options.begin(), options.end());
    server_ = std::make_unique<ChildProcess>(argv, temp("serve.err").string());
    return server_->read_server_port(30s);
  }
  // A visitor past the handshake and the greeting.
  Client visitor(int port) {
    Client client(port);
    EXPECT_THAT(client.handshake(), StartsWith("HTTP/1.1 101"));
    EXPECT_EQ(client.next_json()["type"], "hello");
    return client;
  }
  void expect_still_serving(int port) {
    EXPECT_FALSE(server_->wait(0ms).has_value()) << "the server died: " << file_contents(temp("serve.err"));
    Client page(port);
    EXPECT_THAT(page.get("/"), StartsWith("HTTP/1.1 200"));
    visitor(port);
  }
  void TearDown() override {
    if (server_) {
      server_->signal(SIGTERM);
      EXPECT_EQ(server_->wait(10s), 0) << file_contents(temp("serve.err"));
    }
    TempDirTest::TearDown();
  }
  std::unique_ptr<ChildProcess> server_;
};

TEST_F(ServeServer, ServesThePageAndTheFacePackAndNothingElse) {
  const int port = start_server();
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  Client client(port);
  const std::string page = client.get("/");
  EXPECT_THAT(page, StartsWith("HTTP/1.1 200"));
  EXPECT_THAT(page, HasSubstr("text/html"));
  EXPECT_THAT(page, HasSubstr("Content-Security-Policy: default-src 'self'"));
  EXPECT_THAT(client.get("/app.js"), HasSubstr("text/javascript"));
  EXPECT_THAT(client.get("/face.pack"), HasSubstr("LMFACE01"));
  for (const std::string path :
       {"/etc/passwd", "/../README.md", "/%2e%2e/%2e%2e/etc/passwd", "/result/../../etc/passwd",
        "/result/0123456789abcdef/face.mp4", "/models/grid_s1/face.aam", "/app.js/"})
    EXPECT_THAT(client.get(path), StartsWith("HTTP/1.1 404")) << path;
  Client post(port);
  post.send("POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\n\r\n");
  EXPECT_THAT(post.read_http(), StartsWith("HTTP/1.1 405"));
  Client rebinding(port);  // another site's name for this machine
  EXPECT_THAT(rebinding.get("/", "attacker.example:" + std::to_string(port)),
              AllOf(StartsWith("HTTP/1.1 403"), HasSubstr("loopback")));
}

TEST_F(ServeServer, TheHandshakeIsRefusedFromOtherOriginsAndOtherProtocols) {
  const int port = start_server();
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  EXPECT_THAT(Client(port).handshake("http://attacker.example"),
              AllOf(StartsWith("HTTP/1.1 403"), HasSubstr("Origin")));
  EXPECT_THAT(Client(port).handshake("null"), StartsWith("HTTP/1.1 403"));
  EXPECT_THAT(Client(port).handshake(std::nullopt, "8"), StartsWith("HTTP/1.1 400"));
  Client plain(port);
  EXPECT_THAT(plain.get("/live", "127.0.0.1:" + std::to_string(port)), StartsWith("HTTP/1.1 403"));  // no Origin
  Client good(port);
  const std::string reply = good.handshake();
  EXPECT_THAT(reply, StartsWith("HTTP/1.1 101"));
  EXPECT_THAT(reply, HasSubstr("Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo="));
  const nlohmann::json hello = good.next_json();
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["parameters"], 32);
  EXPECT_EQ(hello["phones"].size(), 41u);
}

TEST_F(ServeServer, GarbageAndOversizedMessagesCloseOnlyTheirOwnConnection) {
  const int port = start_server();
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  Client staying = visitor(port);

  Client garbage = visitor(port);
  garbage.send(std::string("\x81\x05hello", 7));  // unmasked
  std::optional<serve::WebSocketMessage> close = garbage.close_frame();
  ASSERT_TRUE(close);
  EXPECT_EQ(close_code(*close), 1002);
  EXPECT_THAT(close->payload, HasSubstr("masked"));
  EXPECT_TRUE(garbage.closed_within(2s));

  Client oversized = visitor(port);
  oversized.send_frame(Opcode::binary, std::string(100000, 'x'));
  close = oversized.close_frame();
  ASSERT_TRUE(close);
  EXPECT_EQ(close_code(*close), 1009);

  Client nonsense = visitor(port);
  nonsense.send_frame(Opcode::text, "{\"type\": \"format the disk\"}");
  close = nonsense.close_frame();
  ASSERT_TRUE(close);
  EXPECT_EQ(close_code(*close), 1003);
  EXPECT_THAT(close->payload, HasSubstr("unknown type"));

  Client random_bytes = visitor(port);
  std::mt19937 rng(7);
  std::string noise(5000, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  random_bytes.send(noise);
  EXPECT_TRUE(random_bytes.closed_within(5s));

  // The first visitor talks on: a sentence too long is refused with the reason, a short one is
  // spoken (its sound, face frames, and the end).
  staying.send_frame(Opcode::text, nlohmann::json{{"type", "say"}, {"text", std::string(400, 'a')}}.dump());
  const nlohmann::json refusal = staying.next_json();
  EXPECT_EQ(refusal["type"], "error");
  EXPECT_THAT(refusal["message"].get<std::string>(), HasSubstr("at most 300"));
  staying.send_frame(Opcode::text, R"({"type": "say", "text": "bin blue at f two now"})");
  int sound = 0, frames = 0;
  bool done = false;
  while (!done) {
    const std::optional<serve::WebSocketMessage> message = staying.frame();
    ASSERT_TRUE(message);
    if (message->opcode == Opcode::binary) (message->payload[0] == 1 ? sound : frames) += 1;
    if (message->opcode == Opcode::text) done = nlohmann::json::parse(message->payload)["type"] == "done";
  }
  EXPECT_GT(sound, 0);
  EXPECT_GT(frames, 25);
  expect_still_serving(port);
}

TEST_F(ServeServer, VisitorsBeyondTheLimitAndFloodingVisitorsAreToldWhy) {
  const int port = start_server({"--max-visitors", "2", "--max-message-rate", "20"});
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  Client first = visitor(port), second = visitor(port);
  Client third(port);
  EXPECT_THAT(third.handshake(), StartsWith("HTTP/1.1 101"));
  std::optional<serve::WebSocketMessage> close;
  const nlohmann::json busy = third.next_json(&close);
  EXPECT_EQ(busy["type"], "error");
  EXPECT_THAT(busy["message"].get<std::string>(), HasSubstr("2 visitors"));
  close = third.close_frame();
  ASSERT_TRUE(close);
  EXPECT_EQ(close_code(*close), 1013);

  for (int k = 0; k < 800; ++k) second.send_frame(Opcode::text, R"({"type": "stop"})");  // beyond the burst of 400
  close = second.close_frame();
  ASSERT_TRUE(close);
  EXPECT_EQ(close_code(*close), 1008);
  EXPECT_THAT(close->payload, HasSubstr("messages a second"));
  // Its place is free again (the server notices the closed connection at once).
  std::this_thread::sleep_for(500ms);
  Client fourth = visitor(port);
  EXPECT_FALSE(server_->wait(0ms).has_value());
}

TEST_F(ServeServer, AHundredConnectionsOpenedAndDroppedAtRandom) {
  const int port = start_server({"--max-visitors", "8"});
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  Client talking = visitor(port);
  std::mt19937 rng(2026);
  std::vector<std::unique_ptr<Client>> open;
  for (int k = 0; k < 100; ++k) {
    auto connection = std::make_unique<Client>(port);
    Client& client = *connection;
    switch (rng() % 5) {
      case 0:
        break;  // connect only
      case 1:
        client.send("GET / HT");
        break;  // half a request line
      case 2:
        client.handshake();
        break;  // a visitor, gone at once
      case 3:
        client.handshake();
        client.send(std::string("\x82\xfe\x10", 3));
        break;  // half a frame header
      case 4:
        client.send("GET /face.pack HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
        break;  // gone before the reply
    }
    if (rng() % 2 == 0) open.push_back(std::move(connection));  // the rest drop now
    if (open.size() > 6 && rng() % 3 == 0) open.erase(open.begin() + static_cast<long>(rng() % open.size()));
  }
  open.clear();
  std::this_thread::sleep_for(500ms);
  talking.send_frame(Opcode::text, R"({"type": "say", "text": "soon"})");
  bool done = false;
  while (!done) {
    const nlohmann::json message = talking.next_json();
    ASSERT_FALSE(message.is_null());
    done = message["type"] == "done";
  }
  expect_still_serving(port);
}

TEST_F(ServeServer, AnUploadIsAnimatedAndOneTooLargeIsRefused) {
  const int port = start_server({"--max-upload", "1"});
  ASSERT_GT(port, 0) << file_contents(temp("serve.err"));
  const std::string origin = "Origin: http://127.0.0.1:" + std::to_string(port) + "\r\n";
  Client large(port);
  large.send("POST /upload HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n" + origin +
             "Content-Length: 2000000\r\n\r\n");
  EXPECT_THAT(large.read_http(), AllOf(StartsWith("HTTP/1.1 413"), HasSubstr("larger than the 1 MiB")));

  const std::string recording = file_contents(sample_video("bbie9s"));
  ASSERT_LT(recording.size(), 1u << 20);
  Client upload(port);
  upload.send("POST /upload HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n" + origin +
              "Content-Length: " + std::to_string(recording.size()) + "\r\n\r\n" + recording);
  const std::string reply = upload.read_http();
  ASSERT_THAT(reply, StartsWith("HTTP/1.1 200")) << reply;
  const nlohmann::json result = nlohmann::json::parse(reply.substr(reply.find("\r\n\r\n") + 4));
  for (const std::string name : {"face.mp4", "cues.tsv", "visemes.csv", "blendshapes.csv"}) {
    Client download(port);
    const std::string file = download.get(result["files"][name].get<std::string>());
    EXPECT_THAT(file, StartsWith("HTTP/1.1 200")) << name;
    EXPECT_GT(file.size() - file.find("\r\n\r\n"), 100u) << name;
  }
  Client garbage(port);
  garbage.send("POST /upload HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n" + origin +
               "Content-Length: 5000\r\n\r\n" + std::string(5000, 'z'));
  const std::string refused = garbage.read_http();
  EXPECT_THAT(refused, StartsWith("HTTP/1.1 422"));
  EXPECT_THAT(refused, HasSubstr("error"));
  expect_still_serving(port);
}

TEST(ServeCli, RefusesBadOptionsWithOneLine) {
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--port", "70000"}), "--port 70000", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--max-upload", "0"}), "--max-upload", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--max-visitors", "0"}), "--max-visitors", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--lag", "0"}), "--lag", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--face-lag", "-1"}), "--face-lag", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--face-lag", "201"}), "--face-lag", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"serve", "--speaker", "/nonexistent/speaker", "--port", "0"}),
                                "/nonexistent/speaker", 1));
  const CliResult help = run_cli({"serve", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, HasSubstr("--max-visitors"));
}

}  // namespace
}  // namespace lipmotion::testing
