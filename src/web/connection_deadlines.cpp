#include "web/connection_deadlines.hpp"

#include <sys/socket.h>

namespace lipmotion::web {

ConnectionDeadlines::ConnectionDeadlines(std::chrono::seconds deadline) : deadline_(deadline) {
  watcher_ = std::thread([this] { watch(); });
}

ConnectionDeadlines::~ConnectionDeadlines() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  watcher_.join();
}

void ConnectionDeadlines::opened(MHD_Connection* connection) {
  const MHD_ConnectionInfo* info = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_CONNECTION_FD);
  std::lock_guard lock(mutex_);
  open_[connection] = {info ? info->connect_fd : -1, Clock::now(), false, false};
}

void ConnectionDeadlines::closed(MHD_Connection* connection) {
  std::lock_guard lock(mutex_);
  open_.erase(connection);
}

void ConnectionDeadlines::upgraded(MHD_Connection* connection) {
  std::lock_guard lock(mutex_);
  if (const auto it = open_.find(connection); it != open_.end()) it->second.upgraded = true;
}

std::size_t ConnectionDeadlines::open_count() const {
  std::lock_guard lock(mutex_);
  return open_.size();
}

std::size_t ConnectionDeadlines::answering_count() const {
  std::lock_guard lock(mutex_);
  std::size_t count = 0;
  for (const auto& [connection, state] : open_) count += state.answering && !state.upgraded ? 1 : 0;
  return count;
}

void ConnectionDeadlines::on_connection(void* deadlines, MHD_Connection* connection, void**,
                                        MHD_ConnectionNotificationCode code) {
  auto* watch = static_cast<ConnectionDeadlines*>(deadlines);
  if (code == MHD_CONNECTION_NOTIFY_STARTED)
    watch->opened(connection);
  else
    watch->closed(connection);
}

void ConnectionDeadlines::set_waiting(MHD_Connection* connection, bool waiting) {
  std::lock_guard lock(mutex_);
  const auto it = open_.find(connection);
  if (it == open_.end()) return;
  it->second.answering = !waiting;
  it->second.waiting_since = Clock::now();
}

void ConnectionDeadlines::watch() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, std::chrono::milliseconds(100));
    const Clock::time_point now = Clock::now();
    for (auto& [connection, state] : open_)
      if (!state.answering && !state.upgraded && state.fd >= 0 && now - state.waiting_since > deadline_) {
        shutdown(state.fd, SHUT_RDWR);  // libmicrohttpd sees the end of the stream and closes it
        state.fd = -1;
      }
  }
}

}  // namespace lipmotion::web
