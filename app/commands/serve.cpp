// lipmotion serve [--speaker DIR] [--host H] [--port N]: the live page, where a visitor types a
// sentence, talks into the microphone or uploads a recording and watches the speaker's face
// (docs/SERVE.md). Until Ctrl-C or SIGTERM.
#include <iostream>
#include <memory>

#include "command.hpp"
#include "core/log.hpp"
#include "generation_option.hpp"
#include "serve/server.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<serve::ServeOptions>();
  auto upload_mib = std::make_shared<std::size_t>(options->max_upload_bytes >> 20);
  app.footer(
      "Open the printed URL in a browser. The page fetches the face model once and draws the face itself from\n"
      "each frame's parameters, sent with the sound over a WebSocket. Loopback only unless --host says otherwise;\n"
      "plain HTTP, so put it behind a TLS proxy beyond this machine (browsers allow the microphone only on\n"
      "localhost or HTTPS). Nothing but the page's own embedded files and its results is ever served.");
  add_speaker_option(app, options->speaker);
  app.add_option("--host", options->host, "Address to listen on (0.0.0.0: every interface)")->capture_default_str();
  app.add_option("--port", options->port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--max-visitors", options->max_visitors, "Visitors talking to the face at once")
      ->capture_default_str();
  app.add_option("--max-connections", options->max_connections, "HTTP connections open at once; beyond get 503")
      ->capture_default_str();
  app.add_option("--timeout", options->timeout_seconds, "Seconds a request may take to arrive whole")
      ->capture_default_str();
  app.add_option("--max-upload", *upload_mib, "Largest recording accepted, MiB")->capture_default_str();
  app.add_option("--max-text", options->visitor.max_text_characters, "Longest sentence spoken, characters")
      ->capture_default_str();
  app.add_option("--max-message-rate", options->visitor.max_messages_per_second,
                 "WebSocket messages a visitor may send a second (the microphone sends 100)")
      ->capture_default_str();
  app.add_option(
         "--lag", options->visitor.recognizer_lag_frames,
         "Most 10 ms frames the live recogniser waits before deciding a phone (the mouth's delay behind the voice)")
      ->capture_default_str();
  app.add_option("--face-lag", options->visitor.face_lag_frames,
                 "10 ms frames the face's phones wait behind the voice where the recogniser has not decided yet "
                 "(its best path so far; --lag or more: the decided phones only)")
      ->capture_default_str();
  add_generation_option(app, options->generation);
  return [options, upload_mib]() {
    options->max_upload_bytes = *upload_mib << 20;
    // The URL is the command's result (with --port 0 the only way to learn the port): it prints
    // even with --quiet.
    serve::serve(*options, [](const std::string& url) {
      std::cout << "lipmotion serve: open " << url << " ; Ctrl-C stops" << std::endl;
    });
    summarise("lipmotion serve: stopped");
  };
}

const bool registered = register_command("serve", setup);

}  // namespace
}  // namespace lipmotion::cli
