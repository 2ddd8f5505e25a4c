# What the project's web servers share (survey serve, serve): a listening socket of our own, the
# stop signals, the descriptor limit, the deadline on a request arriving whole, and the checks on
# a request's headers that keep a proxy in front and the server agreeing on where it ends.
pkg_check_modules(MICROHTTPD REQUIRED IMPORTED_TARGET GLOBAL libmicrohttpd)

add_library(lipmotion_web STATIC
  connection_deadlines.cpp
  daemon.cpp
  listening_socket.cpp
  request_checks.cpp)
target_link_libraries(lipmotion_web
  PUBLIC lipmotion_core PkgConfig::MICROHTTPD Threads::Threads
  PRIVATE fmt::fmt)
