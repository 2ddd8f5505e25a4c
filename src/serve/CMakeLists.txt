# The live page (`lipmotion serve`): the page's files embedded in the program, the face pack the
# page draws from, the WebSocket protocol (RFC 6455, over libmicrohttpd's upgraded connections;
# SHA-1 and base64 of the handshake from Nettle), and each visitor's speech, recogniser and face.
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET GLOBAL nettle)

set(SERVE_ASSET_DIR ${CMAKE_CURRENT_SOURCE_DIR}/assets)
# URL=FILE pairs joined by "|" (a ;-list would be split on the command line).
set(SERVE_ASSETS "/=${SERVE_ASSET_DIR}/index.html|/app.js=${SERVE_ASSET_DIR}/app.js|/worklet.js=${SERVE_ASSET_DIR}/worklet.js")
set(SERVE_ASSET_FILES ${SERVE_ASSET_DIR}/index.html ${SERVE_ASSET_DIR}/app.js ${SERVE_ASSET_DIR}/worklet.js)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${SERVE_ASSETS}" -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${SERVE_ASSET_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the serve page's files"
  VERBATIM)

add_library(lipmotion_serve STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
  face_pack.cpp
  server.cpp
  uploads.cpp
  visitor.cpp
  websocket.cpp)
target_link_libraries(lipmotion_serve
  PUBLIC lipmotion_align lipmotion_dynamics lipmotion_face lipmotion_core
  PRIVATE lipmotion_synth lipmotion_media lipmotion_web PkgConfig::NETTLE fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
