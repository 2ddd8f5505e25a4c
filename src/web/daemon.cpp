#include "web/daemon.hpp"

#include <fmt/format.h>

#include "core/error.hpp"

namespace lipmotion::web {

MHD_Daemon* start_daemon(ListeningSocket& listening, const std::string& host, const DaemonSettings& settings) {
  const int port = listening.port();
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_USE_ITC;
  if (settings.allow_upgrade) flags |= MHD_ALLOW_UPGRADE;
  if (listening.ipv6()) flags |= MHD_USE_IPv6;
  MHD_Daemon* daemon =
      MHD_start_daemon(flags, 0, nullptr, nullptr, settings.on_request, settings.context,                      //
                       MHD_OPTION_LISTEN_SOCKET, listening.release(),                                          //
                       MHD_OPTION_THREAD_POOL_SIZE, settings.threads,                                          //
                       MHD_OPTION_CONNECTION_LIMIT, settings.max_connections + kRefusalSlots,                  //
                       MHD_OPTION_CONNECTION_TIMEOUT, settings.timeout_seconds,                                //
                       MHD_OPTION_CONNECTION_MEMORY_LIMIT, kConnectionMemory,                                  //
                       MHD_OPTION_STRICT_FOR_CLIENT, 1,                                                        //
                       MHD_OPTION_NOTIFY_COMPLETED, settings.on_completed, settings.context,                   //
                       MHD_OPTION_NOTIFY_CONNECTION, &ConnectionDeadlines::on_connection, settings.deadlines,  //
                       MHD_OPTION_END);
  if (!daemon) throw Error(fmt::format("cannot start the web server on {}:{}", host, port));
  return daemon;
}

}  // namespace lipmotion::web
