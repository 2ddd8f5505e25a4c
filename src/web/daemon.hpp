// The libmicrohttpd daemon both web servers run, with the limits they share: epoll in an internal
// thread pool, strict request parsing, a memory bound per connection, a connection limit with a
// few slots past it so that the extra connections can be told 503, and the deadline on each
// request (ConnectionDeadlines).
#pragma once

#include <cstddef>
#include <string>

#include <microhttpd.h>

#include "web/connection_deadlines.hpp"
#include "web/listening_socket.hpp"

namespace lipmotion::web {

// A connection's whole buffer: request line, headers, and what is read and written at once. A
// browser's request with a cookie needs a few KiB.
inline constexpr std::size_t kConnectionMemory = 32 * 1024;
// Connections above the limit that are still accepted, so that they can be told 503.
inline constexpr unsigned kRefusalSlots = 16;

struct DaemonSettings {
  MHD_AccessHandlerCallback on_request = nullptr;
  MHD_RequestCompletedCallback on_completed = nullptr;
  void* context = nullptr;  // given to both callbacks
  ConnectionDeadlines* deadlines = nullptr;
  unsigned threads = 2;
  unsigned max_connections = 64;  // served; kRefusalSlots more are accepted to be refused
  unsigned timeout_seconds = 10;  // of an idle connection
  bool allow_upgrade = false;     // connections may become WebSockets
};

// The daemon serving `listening` (which it takes over). Error naming HOST:PORT when it cannot start.
MHD_Daemon* start_daemon(ListeningSocket& listening, const std::string& host, const DaemonSettings& settings);

}  // namespace lipmotion::web
