#include "serve/server.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <list>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <microhttpd.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/speaker_locator.hpp"
#include "core/text.hpp"
#include "face/aam_model.hpp"
#include "serve/assets.hpp"
#include "serve/face_pack.hpp"
#include "serve/uploads.hpp"
#include "synth/face_phones.hpp"
#include "synth/speech.hpp"
#include "web/connection_deadlines.hpp"
#include "web/daemon.hpp"
#include "web/listening_socket.hpp"
#include "web/request_checks.hpp"

namespace lipmotion::serve {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxRequestBody = 4096;        // every request but an upload has none
constexpr std::size_t kMaxMessageBytes = 64 * 1024;  // a WebSocket message from the page
constexpr unsigned kServerThreads = 2;
constexpr auto kSendTimeout = std::chrono::seconds(5);  // a visitor that stopped reading
constexpr auto kPingInterval = std::chrono::seconds(15);
constexpr auto kSilenceLimit = std::chrono::seconds(45);  // no message, not even a pong

struct Reply {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
  std::optional<fs::path> file;
  bool close = false;
};

Reply content(int status, std::string content_type, std::string body) {
  Reply reply;
  reply.status = status;
  reply.content_type = std::move(content_type);
  reply.body = std::move(body);
  return reply;
}

Reply text_reply(int status, std::string text, bool close = false) {
  return {status, "text/plain; charset=utf-8", std::move(text) + "\n", std::nullopt, close};
}

bool loopback_host_name(std::string_view host) {
  // The Host header without its port.
  std::string_view name = host;
  if (name.starts_with('['))
    name = name.substr(0, name.find(']') + 1);
  else
    name = name.substr(0, name.find(':'));
  const std::string lower = to_lower(name);
  return lower == "localhost" || lower == "127.0.0.1" || lower == "[::1]";
}

bool is_loopback_address(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.starts_with("127.");
}

// Writes all of `bytes` to a non-blocking socket, waiting for room up to kSendTimeout.
bool send_all(int fd, std::string_view bytes) {
  const Clock::time_point give_up = Clock::now() + kSendTimeout;
  while (!bytes.empty()) {
    const ssize_t sent = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (sent > 0) {
      bytes.remove_prefix(static_cast<std::size_t>(sent));
      continue;
    }
    if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(give_up - Clock::now()).count();
    if (left <= 0) return false;
    pollfd wait{fd, POLLOUT, 0};
    poll(&wait, 1, static_cast<int>(left));
  }
  return true;
}

// One visitor's socket after the upgrade, read and written by its own thread until either side
// closes, the protocol is broken, or the server stops.
void converse(int fd, std::string extra_in, const SpeakerModels& models, const VisitorLimits& limits,
              const std::atomic<bool>& stopping) {
  // Face frames are small writes that must go at once, not wait for the last one's
  // acknowledgement (Nagle's algorithm).
  const int no_delay = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &no_delay, sizeof no_delay);
  bool connected = true;
  const Visitor::Send send = [&](Opcode opcode, std::string_view payload) {
    connected = connected && send_all(fd, websocket_frame(opcode, payload));
    return connected;
  };
  const auto close_with = [&](CloseCode code, std::string_view reason) {
    if (connected) send_all(fd, close_frame(code, reason));
    connected = false;
  };
  Visitor visitor(models, limits, send);
  WebSocketReader reader(kMaxMessageBytes);
  std::vector<WebSocketMessage> messages;
  std::vector<char> buffer(16 * 1024);
  Clock::time_point heard = Clock::now(), pinged = Clock::now();
  visitor.greet();
  std::string_view pending = extra_in;
  while (connected) {
    if (pending.empty()) {
      if (stopping) return close_with(CloseCode::going_away, "the server is stopping");
      pollfd wait{fd, POLLIN, 0};
      if (poll(&wait, 1, 250) <= 0) {
        const Clock::time_point now = Clock::now();
        if (now - heard > kSilenceLimit) return close_with(CloseCode::going_away, "no message for 45 s");
        if (now - pinged > kPingInterval) {
          send(Opcode::ping, "");
          pinged = now;
        }
        continue;
      }
      const ssize_t got = ::recv(fd, buffer.data(), buffer.size(), 0);
      if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
      if (got <= 0) return;  // the visitor went away
      pending = {buffer.data(), static_cast<std::size_t>(got)};
    }
    const std::optional<ProtocolViolation> broken = reader.feed(pending, messages);
    pending = {};
    heard = Clock::now();
    for (const WebSocketMessage& message : messages) {
      if (message.opcode == Opcode::close) return close_with(CloseCode::normal, "");
      if (message.opcode == Opcode::ping) send(Opcode::pong, message.payload);
      if (const std::optional<ProtocolViolation> refused = visitor.on_message(message)) {
        info("a visitor's connection closed: {}", refused->reason);
        return close_with(refused->code, refused->reason);
      }
      if (!connected) return;
    }
    messages.clear();
    if (broken) {
      info("a visitor's connection closed: {}", broken->reason);
      return close_with(broken->code, broken->reason);
    }
  }
}

// The visitors' threads: at most `max` at once; all told to stop, and joined, when the server stops.
class Visitors {
 public:
  Visitors(const SpeakerModels& models, const VisitorLimits& limits, int max)
      : models_(models), limits_(limits), max_(max) {}
  ~Visitors() { stop(); }

  // Takes over an upgraded socket; false (the socket untouched) when `max` visitors are here.
  bool admit(int fd, std::string extra_in, MHD_UpgradeResponseHandle* handle) {
    std::lock_guard lock(mutex_);
    reap();
    if (static_cast<int>(sessions_.size()) >= max_) return false;
    auto& session = sessions_.emplace_back();
    session.done = std::make_shared<std::atomic<bool>>(false);
    session.thread = std::thread([this, fd, extra = std::move(extra_in), handle, done = session.done]() mutable {
      try {
        converse(fd, std::move(extra), models_, limits_, stopping_);
      } catch (const std::exception& e) {
        warn("a visitor's connection failed: {}", describe(e));
      }
      MHD_upgrade_action(handle, MHD_UPGRADE_ACTION_CLOSE);
      *done = true;
    });
    return true;
  }

  void stop() {
    stopping_ = true;
    std::lock_guard lock(mutex_);
    for (Session& session : sessions_)
      if (session.thread.joinable()) session.thread.join();
    sessions_.clear();
  }

 private:
  struct Session {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  void reap() {
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      if (*it->done) {
        it->thread.join();
        it = sessions_.erase(it);
      } else {
        ++it;
      }
    }
  }

  const SpeakerModels& models_;
  const VisitorLimits limits_;
  const int max_;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;
  std::list<Session> sessions_;
};

// Told to a visitor beyond the limit, over the WebSocket, so that the page can show it.
void refuse_visitor(int fd, int max) {
  const std::string message =
      fmt::format("The page has {} visitors already, as many as it takes; please try again in a minute.", max);
  send_all(fd, websocket_frame(Opcode::text, nlohmann::json{{"type", "error"}, {"message", message}}.dump()));
  send_all(fd, close_frame(CloseCode::try_again_later, "too many visitors"));
}

struct UpgradeContext {
  Visitors* visitors;
  int max_visitors;
};

void on_upgrade(void* context, MHD_Connection*, void*, const char* extra_in, std::size_t extra_in_size,
                MHD_socket socket, MHD_UpgradeResponseHandle* handle) {
  auto* upgrade = static_cast<UpgradeContext*>(context);
  std::string extra(extra_in ? extra_in : "", extra_in ? extra_in_size : 0);
  if (!upgrade->visitors->admit(socket, std::move(extra), handle)) {
    refuse_visitor(socket, upgrade->max_visitors);
    MHD_upgrade_action(handle, MHD_UPGRADE_ACTION_CLOSE);
  }
}

// A request in progress: an upload's body goes to a file as it arrives.
struct RequestState {
  bool refused = false;
  std::optional<fs::path> upload_folder;
  std::FILE* upload = nullptr;
  bool write_failed = false;
};

class ServeHttp {
 public:
  ServeHttp(const ServeOptions& options, std::string face_pack, Uploads& uploads, web::ConnectionDeadlines& deadlines,
            UpgradeContext& upgrade)
      : options_(options),
        face_pack_(std::move(face_pack)),
        uploads_(uploads),
        deadlines_(deadlines),
        upgrade_(upgrade),
        loopback_(is_loopback_address(options.host)) {}

  MHD_Result on_request(MHD_Connection* connection, const std::string& url, const std::string& method, const char* data,
                        std::size_t* size, void** context) {
    auto* state = static_cast<RequestState*>(*context);
    if (!state) {
      state = new RequestState;
      *context = state;
      if (std::optional<Reply> refused = check(connection, url, method)) {
        state->refused = true;
        return send(connection, *refused);
      }
      if (url == "/upload") {
        state->upload_folder = uploads_.begin();
        if (!state->upload_folder) {
          state->refused = true;
          return send(connection,
                      text_reply(503, "Another recording is being animated; please try again in a minute.", true));
        }
        state->upload = std::fopen((*state->upload_folder / std::string(Uploads::kRecordingName)).c_str(), "wb");
        state->write_failed = state->upload == nullptr;
      }
      return MHD_YES;
    }
    if (*size > 0) {
      if (state->upload && !state->write_failed)
        state->write_failed = std::fwrite(data, 1, *size, state->upload) != *size;
      *size = 0;
      return MHD_YES;
    }
    if (state->refused) return MHD_YES;
    if (url == "/live") return upgrade(connection);
    if (url == "/upload") {
      deadlines_.answering(connection);  // the animation takes longer than a request may
      return send(connection, finish_upload(*state));
    }
    return send(connection, route(url));
  }

  void on_completed(MHD_Connection* connection, void** context) {
    auto* state = static_cast<RequestState*>(*context);
    if (state) {
      if (state->upload) std::fclose(state->upload);
      if (state->upload_folder) uploads_.abandon(*state->upload_folder);
    }
    delete state;
    *context = nullptr;
    deadlines_.answered(connection);
  }

 private:
  // What the request line and headers alone refuse.
  std::optional<Reply> check(MHD_Connection* connection, const std::string& url, const std::string& method) const {
    if (deadlines_.open_count() > static_cast<std::size_t>(options_.max_connections))
      return text_reply(503, "The server has too many connections at the moment; please try again in a minute.", true);
    const bool upload = url == "/upload";
    if (upload ? method != "POST" : method != "GET" && method != "HEAD")
      return text_reply(405, upload ? "A recording is sent with POST." : "Only GET is served here.", true);
    if (const std::optional<web::Refusal> refused =
            web::check_request_headers(connection, upload ? options_.max_upload_bytes : kMaxRequestBody)) {
      std::string text = refused->text;
      if (refused->status == 413 && upload)
        text = fmt::format("The recording is larger than the {} MiB allowed.", options_.max_upload_bytes >> 20);
      return text_reply(refused->status, text, true);
    }
    const std::string host = web::request_header(connection, "Host");
    // A page on another site could reach a loopback server through a name of its own that
    // resolves here (DNS rebinding): a loopback server answers only its loopback names.
    if (loopback_ && !loopback_host_name(host))
      return text_reply(403, "This server answers only to its loopback address.", true);
    if (url == "/live" || upload) {
      const std::string origin = web::request_header(connection, "Origin");
      if (!same_origin(origin, host))
        return text_reply(403, "Only the page served here may talk to it (Origin check).", true);
    }
    if (upload && web::request_header(connection, "Content-Length").empty())
      return text_reply(411, "The recording must be sent with its length.", true);
    return std::nullopt;
  }

  Reply route(const std::string& url) const {
    if (const Asset* asset = find_asset(url))
      return content(200, std::string(asset->content_type), std::string(asset->body));
    if (url == "/face.pack") return content(200, "application/octet-stream", face_pack_);
    if (url.starts_with("/result/")) {
      const std::string_view rest = std::string_view(url).substr(8);
      const std::size_t slash = rest.find('/');
      if (slash != std::string_view::npos)
        if (const std::optional<fs::path> file = uploads_.find(rest.substr(0, slash), rest.substr(slash + 1))) {
          for (const ResultFile& result : kResultFiles)
            if (result.name == rest.substr(slash + 1)) {
              Reply reply = content(200, std::string(result.content_type), {});
              reply.file = *file;
              return reply;
            }
        }
    }
    return text_reply(404, "There is no such page.");
  }

  Reply finish_upload(RequestState& state) {
    if (state.upload) std::fclose(state.upload);
    state.upload = nullptr;
    const fs::path folder = *state.upload_folder;
    state.upload_folder.reset();
    if (state.write_failed) {
      uploads_.abandon(folder);
      return text_reply(500, "The recording could not be stored.");
    }
    try {
      const std::string id = uploads_.animate(folder);
      nlohmann::json files = nlohmann::json::object();
      for (const ResultFile& result : kResultFiles)
        files[std::string(result.name)] = fmt::format("/result/{}/{}", id, result.name);
      return content(200, "application/json", nlohmann::json{{"id", id}, {"files", files}}.dump());
    } catch (const std::exception& e) {
      return content(422, "application/json", nlohmann::json{{"error", describe(e)}}.dump());
    }
  }

  MHD_Result upgrade(MHD_Connection* connection) {
    const std::string key = web::request_header(connection, "Sec-WebSocket-Key");
    const std::string upgrade = to_lower(web::request_header(connection, "Upgrade"));
    const std::string connection_header = to_lower(web::request_header(connection, "Connection"));
    if (upgrade != "websocket" || connection_header.find("upgrade") == std::string::npos)
      return send(connection, text_reply(426, "This address speaks WebSocket only.", true));
    if (web::request_header(connection, "Sec-WebSocket-Version") != "13" || !is_websocket_key(key))
      return send(connection, text_reply(400, "A WebSocket handshake of RFC 6455 (version 13) is expected.", true));
    MHD_Response* response = MHD_create_response_for_upgrade(&on_upgrade, &upgrade_);
    if (!response) return MHD_NO;
    MHD_add_response_header(response, MHD_HTTP_HEADER_UPGRADE, "websocket");
    MHD_add_response_header(response, "Sec-WebSocket-Accept", websocket_accept(key).c_str());
    deadlines_.upgraded(connection);
    const MHD_Result queued = MHD_queue_response(connection, MHD_HTTP_SWITCHING_PROTOCOLS, response);
    MHD_destroy_response(response);
    return queued;
  }

  MHD_Result send(MHD_Connection* connection, const Reply& reply) {
    MHD_Response* response = nullptr;
    if (reply.file) {
      const int fd = open(reply.file->c_str(), O_RDONLY | O_CLOEXEC);
      std::error_code error;
      const std::uintmax_t size = fs::file_size(*reply.file, error);
      if (fd < 0 || error) {
        if (fd >= 0) close(fd);
        return send(connection, text_reply(404, "There is no such page."));
      }
      response = MHD_create_response_from_fd64(size, fd);
      if (!response) close(fd);
    } else {
      response = MHD_create_response_from_buffer(reply.body.size(), const_cast<char*>(reply.body.data()),
                                                 MHD_RESPMEM_MUST_COPY);
    }
    if (!response) return MHD_NO;
    MHD_add_response_header(response, "Content-Type", reply.content_type.c_str());
    MHD_add_response_header(response, "Cache-Control", "no-store");
    MHD_add_response_header(response, "X-Content-Type-Options", "nosniff");
    // The page fetches nothing from elsewhere, and no other site may frame it.
    MHD_add_response_header(
        response, "Content-Security-Policy",
        "default-src 'self'; style-src 'self' 'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'");
    if (reply.file) MHD_add_response_header(response, "Content-Disposition", "attachment");
    if (reply.close) MHD_add_response_header(response, "Connection", "close");
    deadlines_.answering(connection);
    const MHD_Result queued = MHD_queue_response(connection, static_cast<unsigned>(reply.status), response);
    MHD_destroy_response(response);
    return queued;
  }

  const ServeOptions& options_;
  const std::string face_pack_;
  Uploads& uploads_;
  web::ConnectionDeadlines& deadlines_;
  UpgradeContext& upgrade_;
  const bool loopback_;
};

SpeakerModels load_models(const fs::path& speaker, dynamics::Generation generation, const face::AamModel& face,
                          const fs::path& face_file) {
  SpeakerModels models;
  models.generation = generation;
  models.dynamics = dynamics::load_model(resolve_model({}, speaker, SpeakerModel::dynamics));
  if (face.parameter_count() != models.dynamics->dim())
    throw Error(fmt::format("the face model has {} parameters, the dynamics model {}", face.parameter_count(),
                            models.dynamics->dim()),
                speaker);
  models.aligner = align::load_model(resolve_model({}, speaker, SpeakerModel::aligner));
  models.fps = models.dynamics->fps();
  const std::optional<exports::MouthCalibration> mouth = synth::mouth_shapes_for(face, face_file);
  synth::speak_as_speaker(models.speech, *models.dynamics, mouth ? &*mouth : nullptr);
  return models;
}

}  // namespace

bool same_origin(std::string_view origin, std::string_view host) {
  return !host.empty() && to_lower(origin) == "http://" + to_lower(host);
}

void ServeOptions::validate() const {
  if (port < 0 || port > 65535) throw UsageError(fmt::format("--port {} is not a TCP port (0 to 65535)", port));
  if (host.empty()) throw UsageError("--host is empty");
  if (max_visitors < 1 || max_visitors > 1000)
    throw UsageError(fmt::format("--max-visitors {} is not between 1 and 1000", max_visitors));
  if (max_connections < max_visitors || max_connections > 100000)
    throw UsageError(fmt::format("--max-connections {} is not between --max-visitors and 100000", max_connections));
  if (timeout_seconds < 1 || timeout_seconds > 3600)
    throw UsageError(fmt::format("--timeout {} is not between 1 and 3600 seconds", timeout_seconds));
  if (max_upload_bytes < (std::size_t(1) << 20) || max_upload_bytes > (std::size_t(1) << 32))
    throw UsageError(fmt::format("--max-upload {} MiB is not between 1 and 4096 MiB", max_upload_bytes >> 20));
  visitor.validate();
}

void serve(const ServeOptions& options, const std::function<void(const std::string&)>& ready) {
  options.validate();
  const auto connection_limit = static_cast<unsigned>(options.max_connections);
  web::allow_descriptors(connection_limit + web::kRefusalSlots + 64,
                         fmt::format("--max-connections {}", options.max_connections));
  web::ListeningSocket listening(options.host, options.port);
  const fs::path speaker = find_speaker(options.speaker);
  const fs::path face_file = resolve_model({}, speaker, SpeakerModel::face);
  const face::AamModel face_model = face::AamModel::load(face_file);
  const SpeakerModels models = load_models(speaker, options.generation, face_model, face_file);
  // eSpeak NG loads its library and voice data on first use: done now, not on a visitor's click.
  synth::synthesize("ready", synth::SpeechOptions{});
  Uploads uploads(speaker);
  Visitors visitors(models, options.visitor, options.max_visitors);
  UpgradeContext upgrade{&visitors, options.max_visitors};
  web::ConnectionDeadlines deadlines{std::chrono::seconds(options.timeout_seconds)};
  ServeHttp http(options, make_face_pack(face_model), uploads, deadlines, upgrade);
  const web::BlockedStopSignals stop_signals;

  web::DaemonSettings settings =
      web::settings_for(http, deadlines, kServerThreads, static_cast<unsigned>(connection_limit),
                        static_cast<unsigned>(options.timeout_seconds));
  settings.allow_upgrade = true;
  const int port = listening.port();
  MHD_Daemon* daemon = web::start_daemon(listening, options.host, settings);
  ready(web::server_url(options.host, port));
  stop_signals.wait();
  const int listener = MHD_quiesce_daemon(daemon);
  visitors.stop();  // every visitor's socket closed before the daemon that gave it goes
  MHD_stop_daemon(daemon);
  if (listener >= 0) ::close(listener);
}

}  // namespace lipmotion::serve
