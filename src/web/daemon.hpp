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

// The settings that route the daemon's requests to `handler`'s members
//   MHD_Result on_request(MHD_Connection*, const char* url, const char* method, const char* upload_data,
//                         std::size_t* upload_size, void** request_context);
//   void on_completed(MHD_Connection*, void** request_context);
// (the two servers' own request handling), with its deadlines and limits.
template <class Handler>
DaemonSettings settings_for(Handler& handler, ConnectionDeadlines& deadlines, unsigned threads,
                            unsigned max_connections, unsigned timeout_seconds) {
  DaemonSettings settings;
  settings.on_request = [](void* context, MHD_Connection* connection, const char* url, const char* method, const char*,
                           const char* upload_data, std::size_t* upload_size, void** request_context) {
    return static_cast<Handler*>(context)->on_request(connection, url, method, upload_data, upload_size,
                                                      request_context);
  };
  settings.on_completed = [](void* context, MHD_Connection* connection, void** request_context,
                             MHD_RequestTerminationCode) {
    static_cast<Handler*>(context)->on_completed(connection, request_context);
  };
  settings.context = &handler;
  settings.deadlines = &deadlines;
  settings.threads = threads;
  settings.max_connections = max_connections;
  settings.timeout_seconds = timeout_seconds;
  return settings;
}

// The daemon serving `listening` (which it takes over). Error naming HOST:PORT when it cannot start.
MHD_Daemon* start_daemon(ListeningSocket& listening, const std::string& host, const DaemonSettings& settings);

}  // namespace lipmotion::web
