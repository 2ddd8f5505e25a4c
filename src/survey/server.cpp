#include "survey/server.hpp"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <httplib.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "survey/design.hpp"
#include "survey/pages.hpp"
#include "survey/pool.hpp"
#include "survey/store.hpp"

namespace lipmotion::survey {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCookie = "lipmotion_survey";
constexpr std::size_t kMaxBody = 4096;       // an answer is a few bytes
constexpr std::size_t kVideoChunk = 1 << 16;  // bytes per read while streaming a video
constexpr const char* kHtml = "text/html; charset=utf-8";
constexpr const char* kTokenPattern = "([0-9a-f]{32})";

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::optional<std::string> cookie_token(const httplib::Request& request) {
  const std::string cookies = request.get_header_value("Cookie");
  for (const std::string_view part : split(cookies, ';')) {
    const std::string_view pair = trim(part);
    const std::string prefix = std::string(kCookie) + "=";
    if (pair.starts_with(prefix)) return std::string(pair.substr(prefix.size()));
  }
  return std::nullopt;
}

void send_page(httplib::Response& response, int status, const std::string& html) {
  response.status = status;
  response.set_header("Cache-Control", "no-store");
  response.set_content(html, kHtml);
}

void redirect(httplib::Response& response, const std::string& url) {
  response.set_header("Cache-Control", "no-store");
  response.set_redirect(url, 303);
}

// The next page of a session: its current pair, or the end.
std::string next_url(const Session& session) {
  return session.finished() ? done_url(session.token) : pair_url(session.token, session.answered + 1);
}

std::string status_title(int status) {
  switch (status) {
    case 400: return "Bad request";
    case 404: return "Not found";
    case 405: return "Method not allowed";
    case 409: return "Conflict";
    case 413: return "Request too large";
    default: return fmt::format("Error {}", status);
  }
}

// The test's routes on an HTTP server.
class SurveyServer {
 public:
  SurveyServer(httplib::Server& server, Survey survey, ResponseStore store)
      : survey_(std::move(survey)), store_(std::move(store)), server_(server) {
    server_.Get("/", [this](const httplib::Request& q, httplib::Response& r) { start_page_for(q, r); });
    server_.Post("/start", [this](const httplib::Request& q, httplib::Response& r) { start(q, r); });
    const std::string pair_route = fmt::format("/p/{}/([0-9]{{1,6}})", kTokenPattern);
    server_.Get(pair_route, [this](const httplib::Request& q, httplib::Response& r) { show_pair(q, r); });
    server_.Post(pair_route, [this](const httplib::Request& q, httplib::Response& r) { answer(q, r); });
    server_.Get(fmt::format("/p/{}/done", kTokenPattern),
                [this](const httplib::Request& q, httplib::Response& r) { done(q, r); });
    server_.Get("/v/([0-9a-f]{16})", [this](const httplib::Request& q, httplib::Response& r) { video(q, r); });
    server_.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& r) {
      if (!r.body.empty() || r.status == 416) return httplib::Server::HandlerResponse::Unhandled;
      const std::string text = r.status == 413   ? "The request is too large."
                               : r.status == 404 ? "There is no such page."
                                                 : "The request could not be handled.";
      r.set_content(message_page(status_title(r.status), text, "/", "Go to the start page"), kHtml);
      return httplib::Server::HandlerResponse::Handled;
    }));
    server_.set_exception_handler([](const httplib::Request& q, httplib::Response& r, std::exception_ptr failure) {
      std::string what = "unknown failure";
      try {
        std::rethrow_exception(failure);
      } catch (const std::exception& e) {
        what = describe(e);
      } catch (...) {
      }
      warn("{} {}: {}", q.method, q.path, what);
      send_page(r, 500, message_page("Server error", "The answer could not be handled; please try again."));
    });
  }

 private:
  std::optional<Session> session_of(const httplib::Request& request, httplib::Response& response) {
    std::optional<Session> session = store_.find_session(request.matches[1].str());
    if (!session)
      send_page(response, 404, message_page("Unknown participant", "This link does not belong to a session of the test.",
                                            "/", "Start the test"));
    return session;
  }

  void start_page_for(const httplib::Request& request, httplib::Response& response) {
    std::optional<std::string> resume;
    if (const std::optional<std::string> token = cookie_token(request))
      if (const std::optional<Session> session = store_.find_session(*token); session && !session->finished())
        resume = next_url(*session);
    send_page(response, 200, start_page(survey_.pairs_per_participant(), resume));
  }

  void start(const httplib::Request& request, httplib::Response& response) {
    const Session session = store_.start_session(
        [this](std::int64_t ordinal) {
          std::vector<StoredTrial> trials;
          for (Trial& trial :
               make_design(survey_.methods, survey_.clips, participant_seed(survey_.seed, static_cast<std::uint64_t>(ordinal)))) {
            const std::string left = survey_.video(trial.clip, trial.left_method).id;
            const std::string right = survey_.video(trial.clip, trial.right_method).id;
            trials.push_back({std::move(trial), left, right});
          }
          return trials;
        },
        request.get_header_value("User-Agent"), now_seconds());
    info("participant {} started", session.ordinal);
    response.set_header("Set-Cookie", fmt::format("{}={}; Path=/; HttpOnly; SameSite=Lax", kCookie, session.token));
    redirect(response, next_url(session));
  }

  void show_pair(const httplib::Request& request, httplib::Response& response) {
    const std::optional<Session> session = session_of(request, response);
    if (!session) return;
    const std::optional<std::int64_t> pair = parse_integer(request.matches[2].str());
    if (session->finished() || !pair || *pair != static_cast<std::int64_t>(session->answered + 1)) {
      redirect(response, next_url(*session));  // the back button, or a bookmark: back to where the session is
      return;
    }
    const StoredTrial& trial = session->trials[session->answered];
    store_.mark_shown(session->ordinal, trial.trial.pair, now_seconds());
    const SurveyVideo* left = survey_.find_video(trial.left_video);
    const SurveyVideo* right = survey_.find_video(trial.right_video);
    if (!left || !right) throw Error("the database names a video that the test file does not have", store_.file());
    send_page(response, 200,
              pair_page({session->token, trial.trial.pair, session->trials.size(), "/v/" + left->id, "/v/" + right->id,
                         video_content_type(left->file), video_content_type(right->file)}));
  }

  void answer(const httplib::Request& request, httplib::Response& response) {
    const std::optional<std::int64_t> pair = parse_integer(request.matches[2].str());
    const std::optional<Choice> choice = parse_choice(request.get_param_value("choice"));
    if (!choice || request.get_param_value_count("choice") != 1) {
      send_page(response, 400, message_page("Bad answer", "An answer is one of: left, right, undecided."));
      return;
    }
    const std::string token = request.matches[1].str();
    const AnswerOutcome outcome = store_.record_answer(token, static_cast<std::size_t>(*pair), *choice, now_seconds());
    if (outcome == AnswerOutcome::unknown_participant) {
      session_of(request, response);
      return;
    }
    const std::optional<Session> session = store_.find_session(token);
    switch (outcome) {
      case AnswerOutcome::recorded:
        info("participant {} answered pair {}: {}", session->ordinal, *pair, choice_name(*choice));
        redirect(response, next_url(*session));
        return;
      case AnswerOutcome::already_answered:
        send_page(response, 409, message_page("Already answered", "This pair was answered before; answers cannot change.",
                                              next_url(*session), "Go on"));
        return;
      case AnswerOutcome::out_of_order:
      case AnswerOutcome::unknown_participant:
        send_page(response, 409, message_page("Not this pair", "The answer is for a pair that is not the current one.",
                                              next_url(*session), "Go to the current pair"));
        return;
    }
  }

  void done(const httplib::Request& request, httplib::Response& response) {
    const std::optional<Session> session = session_of(request, response);
    if (!session) return;
    if (!session->finished()) {
      redirect(response, next_url(*session));
      return;
    }
    send_page(response, 200, done_page(session->trials.size()));
  }

  void video(const httplib::Request& request, httplib::Response& response) {
    const SurveyVideo* video = survey_.find_video(request.matches[1].str());
    if (!video) {
      response.status = 404;
      return;
    }
    auto file = std::make_shared<std::ifstream>(video->file, std::ios::binary);
    std::error_code error;
    const std::uintmax_t size = fs::file_size(video->file, error);
    if (!*file || error) throw Error("cannot read the video", video->file);
    std::vector<std::pair<std::int64_t, std::int64_t>> ranges;
    for (const auto& [first, last] : request.ranges) ranges.emplace_back(first, last);
    // cpp-httplib 0.11 would apply the ranges itself, unchecked (a range past the end came out
    // as an 18-exabyte Content-Length): they are resolved here and taken off the request, which
    // the library owns as a mutable object and hands to handlers as const.
    const_cast<httplib::Request&>(request).ranges.clear();
    response.set_header("Accept-Ranges", "bytes");
    response.set_header("Cache-Control", "private, max-age=3600");
    const std::optional<ByteRange> range = resolve_byte_range(ranges, size);
    if (!range) {
      response.set_header("Content-Range", fmt::format("bytes */{}", size));
      send_page(response, 416, message_page("Range not satisfiable", "The video is not that long."));
      return;
    }
    if (range->partial) {
      response.status = 206;
      response.set_header("Content-Range",
                          fmt::format("bytes {}-{}/{}", range->first, range->first + range->length - 1, size));
    }
    const std::uintmax_t start = range->first;
    response.set_content_provider(
        static_cast<std::size_t>(range->length), video_content_type(video->file),
        [file, start](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
          std::vector<char> buffer(std::min(length, kVideoChunk));
          file->clear();
          file->seekg(static_cast<std::streamoff>(start + offset));
          file->read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
          const std::streamsize got = file->gcount();
          if (got <= 0) return false;
          return sink.write(buffer.data(), static_cast<std::size_t>(got));
        });
  }

  Survey survey_;
  ResponseStore store_;
  httplib::Server& server_;
};

// SIGINT and SIGTERM are blocked in every thread and taken by one watcher thread with sigwait:
// it can then stop the server with ordinary calls (a signal handler could not).
class StopOnSignal {
 public:
  explicit StopOnSignal(httplib::Server& server) : server_(server) {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, &previous_);
    watcher_ = std::thread([this] {
      int signal = 0;
      sigwait(&signals_, &signal);
      // A signal that comes before listening starts must still stop it once it has started.
      while (!finished_ && !server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      server_.stop();
    });
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  ~StopOnSignal() {
    finished_ = true;
    pthread_kill(watcher_.native_handle(), SIGTERM);  // wakes the watcher when no signal came
    watcher_.join();
    pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
  }

 private:
  httplib::Server& server_;
  sigset_t signals_{}, previous_{};
  std::atomic<bool> finished_{false};
  std::thread watcher_;
};

}  // namespace

std::optional<ByteRange> resolve_byte_range(std::span<const std::pair<std::int64_t, std::int64_t>> ranges,
                                           std::uintmax_t size) {
  if (ranges.size() != 1) return ByteRange{0, size, false};
  const auto [first, last] = ranges.front();
  if (size == 0) return std::nullopt;
  if (first < 0) {  // "-N": the last N bytes
    if (last <= 0) return std::nullopt;
    const std::uintmax_t length = std::min<std::uintmax_t>(static_cast<std::uintmax_t>(last), size);
    return ByteRange{size - length, length, true};
  }
  const auto start = static_cast<std::uintmax_t>(first);
  if (start >= size || (last >= 0 && last < first)) return std::nullopt;
  const std::uintmax_t end = last < 0 ? size - 1 : std::min<std::uintmax_t>(static_cast<std::uintmax_t>(last), size - 1);
  return ByteRange{start, end - start + 1, true};
}

void ServeOptions::validate() const {
  if (test.empty()) throw UsageError("survey serve needs the test file from survey prepare (survey.json)");
  if (database.empty()) throw UsageError("survey serve needs a response database (--db responses.sqlite)");
  if (port < 0 || port > 65535) throw UsageError(fmt::format("--port {} is not a TCP port (0 to 65535)", port));
  if (host.empty()) throw UsageError("--host is empty");
}

void serve(const ServeOptions& options, const std::function<void(const std::string&)>& ready) {
  options.validate();
  Survey survey = load_survey(options.test);
  std::vector<fs::path> inputs = {options.test};
  for (const SurveyVideo& video : survey.videos) inputs.push_back(video.file);
  ensure_not_an_input(options.database, inputs);
  // A browser that stops a video download closes the socket under a write: that must be an
  // error for the one connection, not a signal that ends the server.
  signal(SIGPIPE, SIG_IGN);

  httplib::Server http;
  http.set_payload_max_length(kMaxBody);
  http.set_keep_alive_timeout(2);  // idle connections must not hold up a shutdown for long
  // Bound before the database is opened: a busy port leaves no new database behind.
  const int port = options.port == 0 ? http.bind_to_any_port(options.host)
                                     : (http.bind_to_port(options.host, options.port) ? options.port : -1);
  if (port < 0)
    throw Error(fmt::format("cannot listen on {}:{} (is the port in use, or the address not this machine's?)",
                            options.host, options.port));
  ResponseStore store = ResponseStore::open_for_test(options.database, survey, now_seconds());
  SurveyServer routes(http, std::move(survey), std::move(store));
  StopOnSignal stop_on_signal(http);
  const std::string shown_host = options.host == "0.0.0.0" ? "localhost" : options.host;
  ready(fmt::format("http://{}:{}/", shown_host, port));
  if (!http.listen_after_bind()) throw Error("the server stopped unexpectedly");
}

}  // namespace lipmotion::survey
