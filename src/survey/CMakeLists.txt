# The forced-choice test (paper section 4, Table 1): the pool and its design, the web server,
# the response store and the analysis. SQLite is used only in this stage (cpp-httplib only by its
# tests, as an HTTP client); the web server's shared parts are lipmotion_web's (libmicrohttpd).
pkg_check_modules(SQLITE REQUIRED IMPORTED_TARGET GLOBAL sqlite3)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(lipmotion_survey STATIC
  analysis.cpp
  design.cpp
  pages.cpp
  pool.cpp
  report.cpp
  request.cpp
  server.cpp
  statistics.cpp
  store.cpp)
target_link_libraries(lipmotion_survey
  PUBLIC lipmotion_core nlohmann_json::nlohmann_json
  PRIVATE lipmotion_eval lipmotion_media lipmotion_web PkgConfig::SQLITE fmt::fmt Threads::Threads)
