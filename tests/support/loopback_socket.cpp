#include "support/loopback_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <regex>
#include <utility>

namespace lipmotion::testing {

LoopbackSocket::LoopbackSocket(int port, std::chrono::milliseconds timeout) : port_(port) {
  fd_ = socket(AF_INET, SOCK_STREAM, 0);
  if (fd_ < 0) return;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  timeval wait{static_cast<time_t>(timeout.count() / 1000), static_cast<suseconds_t>(timeout.count() % 1000 * 1000)};
  setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
  setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &wait, sizeof wait);
  if (connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd_);
    fd_ = -1;
  }
}

LoopbackSocket::LoopbackSocket(LoopbackSocket&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), port_(other.port_), buffered_(std::move(other.buffered_)) {}

LoopbackSocket::~LoopbackSocket() {
  if (fd_ >= 0) close(fd_);
}

bool LoopbackSocket::send(std::string_view bytes) {
  return fd_ >= 0 && ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
}

void LoopbackSocket::end_sending() {
  if (fd_ >= 0) shutdown(fd_, SHUT_WR);
}

bool LoopbackSocket::fill(std::size_t count) {
  char buffer[8192];
  while (buffered_.size() < count) {
    if (fd_ < 0) return false;
    const ssize_t got = recv(fd_, buffer, sizeof buffer, 0);
    if (got <= 0) return false;
    buffered_.append(buffer, static_cast<std::size_t>(got));
  }
  return true;
}

std::string LoopbackSocket::take(std::size_t count) {
  std::string taken = buffered_.substr(0, std::min(count, buffered_.size()));
  buffered_.erase(0, taken.size());
  return taken;
}

std::string LoopbackSocket::read_response() {
  while (buffered_.find("\r\n\r\n") == std::string::npos)
    if (!fill(buffered_.size() + 1)) return take(buffered_.size());
  const std::size_t head_end = buffered_.find("\r\n\r\n") + 4;
  std::smatch length;
  const std::string head = buffered_.substr(0, head_end);
  const std::size_t body = std::regex_search(head, length, std::regex("Content-Length: ([0-9]+)", std::regex::icase))
                               ? std::stoul(length[1])
                               : 0;
  fill(head_end + body);
  return take(head_end + body);
}

std::string LoopbackSocket::read_until_closed() {
  while (fill(buffered_.size() + 1)) {
  }
  return take(buffered_.size());
}

bool LoopbackSocket::closed_within(std::chrono::milliseconds timeout) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + timeout;
  char buffer[4096];
  while (fd_ >= 0 && Clock::now() < deadline) {
    pollfd watched{fd_, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (poll(&watched, 1, static_cast<int>(std::max<long>(left.count(), 1))) <= 0) return false;
    if (recv(fd_, buffer, sizeof buffer, MSG_DONTWAIT) <= 0) return true;
  }
  return false;
}

}  // namespace lipmotion::testing
