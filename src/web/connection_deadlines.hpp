// Every open connection of a libmicrohttpd server and whether it is waiting for a request, since
// when: a watcher thread shuts down those whose request has not arrived whole within the deadline
// (slow senders and idle keep-alives alike). libmicrohttpd's own timeout only closes connections
// that are silent. A connection upgraded to another protocol (a WebSocket) belongs to whoever
// took it over and is never shut down here.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <unordered_map>

#include <microhttpd.h>

namespace lipmotion::web {

class ConnectionDeadlines {
 public:
  explicit ConnectionDeadlines(std::chrono::seconds deadline);
  ConnectionDeadlines(const ConnectionDeadlines&) = delete;
  ConnectionDeadlines& operator=(const ConnectionDeadlines&) = delete;
  ~ConnectionDeadlines();

  void opened(MHD_Connection* connection);
  // Called by libmicrohttpd before it closes the socket: the watcher never touches a closed one.
  void closed(MHD_Connection* connection);
  void answering(MHD_Connection* connection) { set_waiting(connection, false); }
  void answered(MHD_Connection* connection) { set_waiting(connection, true); }
  void upgraded(MHD_Connection* connection);

  std::size_t open_count() const;
  std::size_t answering_count() const;

  // For MHD_OPTION_NOTIFY_CONNECTION with this object as its closure.
  static void on_connection(void* deadlines, MHD_Connection* connection, void**, MHD_ConnectionNotificationCode code);

 private:
  using Clock = std::chrono::steady_clock;
  struct State {
    int fd = -1;
    Clock::time_point waiting_since;
    bool answering = false;
    bool upgraded = false;
  };

  void set_waiting(MHD_Connection* connection, bool waiting);
  void watch();

  const std::chrono::seconds deadline_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::unordered_map<MHD_Connection*, State> open_;
  std::thread watcher_;
};

}  // namespace lipmotion::web
