// The process-level parts of a web server: a listening socket of our own (so that a busy port is
// found before anything else is opened), the descriptor limit that its connections need, and the
// stop signals taken with sigwait.
#pragma once

#include <signal.h>
#include <sys/resource.h>

#include <string>
#include <string_view>

namespace lipmotion::web {

class ListeningSocket {
 public:
  // UsageError-free: Error naming the address when the port is in use or the address not ours.
  ListeningSocket(const std::string& host, int port);
  ListeningSocket(const ListeningSocket&) = delete;
  ListeningSocket& operator=(const ListeningSocket&) = delete;
  ~ListeningSocket();
  // libmicrohttpd takes it over (and closes it when stopped).
  int release();
  int port() const { return port_; }
  bool ipv6() const { return ipv6_; }

 private:
  int fd_ = -1, port_ = 0;
  bool ipv6_ = false;
};

// Raises the soft `ulimit -n` to `needed` if the hard limit allows; UsageError naming `what`
// (the option that asks for it, e.g. "--max-connections 512") when it does not.
void allow_descriptors(rlim_t needed, std::string_view what);

// SIGINT and SIGTERM blocked in this thread (and so in the server's threads, started after) and
// taken with sigwait; the previous mask is restored at the end.
class BlockedStopSignals {
 public:
  BlockedStopSignals();
  BlockedStopSignals(const BlockedStopSignals&) = delete;
  BlockedStopSignals& operator=(const BlockedStopSignals&) = delete;
  ~BlockedStopSignals();
  void wait() const;

 private:
  sigset_t signals_{}, previous_{};
};

// "http://HOST:PORT/" as a visitor would type it (0.0.0.0 shown as localhost).
std::string server_url(const std::string& host, int port);

}  // namespace lipmotion::web
