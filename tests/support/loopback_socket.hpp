// A raw TCP client to a server on 127.0.0.1, for the tests that speak HTTP or WebSocket to
// lipmotion's servers byte by byte (their limits, refusals and abuse): every read has a timeout,
// so a test can never hang on a server that stops answering.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>

namespace lipmotion::testing {

class LoopbackSocket {
 public:
  // Connects to 127.0.0.1:port; sends and receives give up after `timeout`. connected() is false
  // when the connection was refused.
  explicit LoopbackSocket(int port, std::chrono::milliseconds timeout = std::chrono::seconds(5));
  LoopbackSocket(const LoopbackSocket&) = delete;
  LoopbackSocket& operator=(const LoopbackSocket&) = delete;
  LoopbackSocket(LoopbackSocket&& other) noexcept;
  ~LoopbackSocket();

  bool connected() const { return fd_ >= 0; }
  int port() const { return port_; }
  // All of `bytes` sent (false when not, or not connected).
  bool send(std::string_view bytes);
  void end_sending();  // shuts down the sending side

  // Received bytes not yet taken.
  const std::string& buffered() const { return buffered_; }
  // Receives until at least `count` bytes are buffered (false at the end of the stream or the timeout).
  bool fill(std::size_t count);
  // The first `count` buffered bytes (fewer if fewer are buffered), removed from the buffer.
  std::string take(std::size_t count);

  // One HTTP response: its head and, when it states a Content-Length, that many bytes of body;
  // the connection stays open. At the end of the stream or the timeout, whatever arrived.
  std::string read_response();
  // Everything until the server closes the connection (or the timeout).
  std::string read_until_closed();
  // Whether the server closes the connection within `timeout` (what it sends before is dropped).
  bool closed_within(std::chrono::milliseconds timeout);

 private:
  int fd_ = -1;
  int port_ = 0;
  std::string buffered_;
};

}  // namespace lipmotion::testing
