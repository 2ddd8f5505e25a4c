// `lipmotion serve`: the live page (docs/SERVE.md). libmicrohttpd serves the page's embedded
// files, the face pack, uploads and their results, and hands /live over to the WebSocket code
// after the upgrade: each visitor's socket is then read and written by a thread of its own.
//   GET  /  /app.js  /worklet.js   the page (embedded in the program; nothing else is served)
//   GET  /face.pack                 the face model as the page draws it (serve/face_pack.hpp)
//   GET  /live                      the WebSocket (same origin only)
//   POST /upload                    a recording (the body, any format FFmpeg reads): its face as
//                                   an MP4, cues, visemes and blendshapes; JSON with their links
//   GET  /result/ID/FILE            one of those files
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "serve/visitor.hpp"

namespace lipmotion::serve {

struct ServeOptions {
  std::filesystem::path speaker;   // empty: the default speaker (core/speaker_locator.hpp)
  std::string host = "127.0.0.1";  // another address (0.0.0.0) lets other machines in
  int port = 8080;                 // 0: any free port
  int max_visitors = 4;            // WebSockets open at once
  int max_connections = 64;        // HTTP connections open at once
  int timeout_seconds = 10;        // a request arriving whole; a silent connection
  std::size_t max_upload_bytes = 16u << 20;
  VisitorLimits visitor;
  dynamics::Generation generation = dynamics::Generation::motion_filtered;  // as SpeakerModels'
  void validate() const;                                                    // UsageError
};

// Serves until SIGINT or SIGTERM; `ready` is called with the URL once connections are accepted.
void serve(const ServeOptions& options, const std::function<void(const std::string& url)>& ready);

// Whether a WebSocket request's Origin is the page's own: "http://" + its Host.
bool same_origin(std::string_view origin, std::string_view host);

}  // namespace lipmotion::serve
