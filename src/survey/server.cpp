#include "survey/server.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <microhttpd.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "survey/design.hpp"
#include "survey/pages.hpp"
#include "survey/pool.hpp"
#include "survey/request.hpp"
#include "survey/store.hpp"
#include "web/connection_deadlines.hpp"
#include "web/daemon.hpp"
#include "web/listening_socket.hpp"
#include "web/request_checks.hpp"

namespace lipmotion::survey {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

constexpr unsigned kServerThreads = 4;  // an SQLite commit on one does not hold up the others
constexpr const char* kHtml = "text/html; charset=utf-8";

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// What a route answers: a page, or a byte range of a video file.
struct Reply {
  int status = 200;
  std::string content_type = kHtml;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::optional<fs::path> file;  // sent from `first`, `length` bytes, instead of the body
  std::uintmax_t first = 0, length = 0;
  bool close = false;  // the connection is closed after it (the request was not read whole)
};

Reply page(int status, std::string html) {
  Reply reply;
  reply.status = status;
  reply.body = std::move(html);
  reply.headers.emplace_back("Cache-Control", "no-store");
  return reply;
}

Reply redirect(const std::string& url) {
  Reply reply = page(303, "");
  reply.headers.emplace_back("Location", url);
  return reply;
}

std::string status_title(int status) {
  switch (status) {
    case 400:
      return "Bad request";
    case 404:
      return "Not found";
    case 411:
      return "Length required";
    case 413:
      return "Request too large";
    case 503:
      return "Busy";
    default:
      return fmt::format("Error {}", status);
  }
}

// A refusal of the request itself, after which the connection is closed.
Reply refusal(int status, std::string_view text) {
  Reply reply = page(status, message_page(status_title(status), text, "/", "Go to the start page"));
  reply.close = true;
  return reply;
}

Reply not_found() {
  return page(404, message_page(status_title(404), "There is no such page.", "/", "Go to the start page"));
}

// The next page of a session: its current pair, or the end.
std::string next_url(const Session& session) {
  return session.finished() ? done_url(session.token) : pair_url(session.token, session.answered + 1);
}

// A request as the routes see it: read whole, its header lookups from the connection.
struct Request {
  MHD_Connection* connection = nullptr;
  std::string method, path, body;
  std::string header(const char* name) const {
    const char* value = MHD_lookup_connection_value(connection, MHD_HEADER_KIND, name);
    return value ? value : "";
  }
};

// The test's routes.
class SurveyRoutes {
 public:
  SurveyRoutes(Survey survey, ResponseStore store) : survey_(std::move(survey)), store_(std::move(store)) {}

  Reply route(const Request& request) {
    using Kind = Route::Kind;
    const Route route = route_of(request.method, request.path);
    switch (route.kind) {
      case Kind::start_page:
        return start_page_for(request);
      case Kind::start:
        return start(request);
      case Kind::pair_page:
        return show_pair(route.token, route.pair);
      case Kind::answer:
        return answer(request, route.token, route.pair);
      case Kind::done:
        return done(route.token);
      case Kind::video:
        return video(request, route.video);
      case Kind::not_found:
        break;
    }
    return not_found();
  }

 private:
  static Reply unknown_participant() {
    return page(404, message_page("Unknown participant", "This link does not belong to a session of the test.", "/",
                                  "Start the test"));
  }

  Reply start_page_for(const Request& request) {
    std::optional<std::string> resume;
    if (const std::optional<std::string> token = session_cookie(request.header("Cookie")))
      if (const std::optional<Session> session = store_.find_session(*token); session && !session->finished())
        resume = next_url(*session);
    return page(200, start_page(survey_.pairs_per_participant(), resume));
  }

  Reply start(const Request& request) {
    const Session session = store_.start_session(
        [this](std::int64_t ordinal) {
          std::vector<StoredTrial> trials;
          for (Trial& trial : make_design(survey_.methods, survey_.clips,
                                          participant_seed(survey_.seed, static_cast<std::uint64_t>(ordinal)))) {
            const std::string left = survey_.video(trial.clip, trial.left_method).id;
            const std::string right = survey_.video(trial.clip, trial.right_method).id;
            trials.push_back({std::move(trial), left, right});
          }
          return trials;
        },
        request.header("User-Agent"), now_seconds());
    info("participant {} started", session.ordinal);
    Reply reply = redirect(next_url(session));
    reply.headers.emplace_back("Set-Cookie",
                               fmt::format("{}={}; Path=/; HttpOnly; SameSite=Lax", kSessionCookie, session.token));
    return reply;
  }

  Reply show_pair(const std::string& token, const std::string& pair_text) {
    const std::optional<Session> session = store_.find_session(token);
    if (!session) return unknown_participant();
    const std::optional<std::int64_t> pair = parse_integer(pair_text);
    if (session->finished() || !pair || *pair != static_cast<std::int64_t>(session->answered + 1))
      return redirect(next_url(*session));  // the back button, or a bookmark: back to where the session is
    const StoredTrial& trial = session->trials[session->answered];
    store_.mark_shown(session->ordinal, trial.trial.pair, now_seconds());
    const SurveyVideo* left = survey_.find_video(trial.left_video);
    const SurveyVideo* right = survey_.find_video(trial.right_video);
    if (!left || !right) throw Error("the database names a video that the test file does not have", store_.file());
    return page(200, pair_page({session->token, trial.trial.pair, session->trials.size(), "/v/" + left->id,
                                "/v/" + right->id, video_content_type(left->file), video_content_type(right->file)}));
  }

  Reply answer(const Request& request, const std::string& token, const std::string& pair_text) {
    const std::optional<Choice> choice = answer_choice(request.header("Content-Type"), request.body);
    if (!choice) return page(400, message_page("Bad answer", "An answer is one of: left, right, undecided."));
    const std::optional<std::int64_t> pair = parse_integer(pair_text);
    const AnswerOutcome outcome = store_.record_answer(token, static_cast<std::size_t>(*pair), *choice, now_seconds());
    if (outcome == AnswerOutcome::unknown_participant) return unknown_participant();
    const std::optional<Session> session = store_.find_session(token);
    switch (outcome) {
      case AnswerOutcome::recorded:
        info("participant {} answered pair {}: {}", session->ordinal, *pair, choice_name(*choice));
        return redirect(next_url(*session));
      case AnswerOutcome::already_answered:
        return page(409, message_page("Already answered", "This pair was answered before; answers cannot change.",
                                      next_url(*session), "Go on"));
      case AnswerOutcome::out_of_order:
      case AnswerOutcome::unknown_participant:
        break;
    }
    return page(409, message_page("Not this pair", "The answer is for a pair that is not the current one.",
                                  next_url(*session), "Go to the current pair"));
  }

  Reply done(const std::string& token) {
    const std::optional<Session> session = store_.find_session(token);
    if (!session) return unknown_participant();
    if (!session->finished()) return redirect(next_url(*session));
    return page(200, done_page(session->trials.size()));
  }

  Reply video(const Request& request, const std::string& id) {
    const SurveyVideo* video = survey_.find_video(id);
    if (!video) return not_found();
    std::error_code error;
    const std::uintmax_t size = fs::file_size(video->file, error);
    if (error) throw Error("cannot read the video", video->file);
    const std::string range_header = request.header("Range");
    std::optional<std::vector<std::pair<std::int64_t, std::int64_t>>> ranges;
    if (range_header.empty())
      ranges.emplace();
    else
      ranges = parse_byte_ranges(range_header);
    const std::optional<ByteRange> range = ranges ? resolve_byte_range(*ranges, size) : std::nullopt;
    if (!range) {
      Reply reply = page(416, message_page("Range not satisfiable", "The video is not that long."));
      reply.headers.emplace_back("Content-Range", fmt::format("bytes */{}", size));
      return reply;
    }
    Reply reply;
    reply.status = range->partial ? 206 : 200;
    reply.content_type = video_content_type(video->file);
    reply.headers.emplace_back("Accept-Ranges", "bytes");
    reply.headers.emplace_back("Cache-Control", "private, max-age=3600");
    if (range->partial)
      reply.headers.emplace_back("Content-Range",
                                 fmt::format("bytes {}-{}/{}", range->first, range->first + range->length - 1, size));
    reply.file = video->file;
    reply.first = range->first;
    reply.length = range->length;
    return reply;
  }

  Survey survey_;
  ResponseStore store_;
};

// A request in progress: its body so far.
struct Upload {
  std::string body;
  bool refused = false;  // a reply was queued before the body was read
};

// The server as libmicrohttpd calls it: checks on the headers, the body read up to its limit,
// then the route's reply; failures become a 500 page.
class SurveyHttp {
 public:
  SurveyHttp(SurveyRoutes& routes, web::ConnectionDeadlines& deadlines, std::size_t max_connections)
      : routes_(routes), deadlines_(deadlines), max_connections_(max_connections) {}

  MHD_Result on_request(MHD_Connection* connection, const char* url, const char* method, const char* upload_data,
                        std::size_t* upload_size, void** request_context) {
    auto* upload = static_cast<Upload*>(*request_context);
    if (!upload) {  // the headers are in
      upload = new Upload;
      *request_context = upload;
      if (const std::optional<Reply> refused = check_headers(connection)) {
        upload->refused = true;
        return send(connection, *refused);
      }
      return MHD_YES;
    }
    if (*upload_size > 0) {  // at most kMaxRequestBody in all: check_headers saw to that
      if (!upload->refused) upload->body.append(upload_data, *upload_size);
      *upload_size = 0;
      return MHD_YES;
    }
    if (upload->refused) return MHD_YES;
    Request request{connection, method, url, std::move(upload->body)};
    return send(connection, reply_to(request));
  }

  void on_completed(MHD_Connection* connection, void** request_context) {
    delete static_cast<Upload*>(*request_context);
    *request_context = nullptr;
    deadlines_.answered(connection);
  }

 private:
  // What the request line and headers alone refuse (nullopt: read the body and route it).
  std::optional<Reply> check_headers(MHD_Connection* connection) const {
    if (deadlines_.open_count() > max_connections_)
      return refusal(503, "The test has too many visitors at the moment; please try again in a minute.");
    if (const std::optional<web::Refusal> refused = web::check_request_headers(connection, kMaxRequestBody))
      return refusal(refused->status, refused->text);
    return std::nullopt;
  }

  Reply reply_to(const Request& request) {
    try {
      return routes_.route(request);
    } catch (const std::exception& e) {
      warn("{} {}: {}", request.method, request.path, describe(e));
    }
    return page(500, message_page("Server error", "The answer could not be handled; please try again."));
  }

  MHD_Result send(MHD_Connection* connection, const Reply& reply) {
    MHD_Response* response = make_response(reply);
    if (!response) return MHD_NO;  // closes the connection
    MHD_add_response_header(response, "Content-Type", reply.content_type.c_str());
    for (const auto& [name, value] : reply.headers) MHD_add_response_header(response, name.c_str(), value.c_str());
    if (reply.close) MHD_add_response_header(response, "Connection", "close");
    deadlines_.answering(connection);
    const MHD_Result queued = MHD_queue_response(connection, static_cast<unsigned>(reply.status), response);
    MHD_destroy_response(response);
    return queued;
  }

  static MHD_Response* make_response(const Reply& reply) {
    if (!reply.file)
      return MHD_create_response_from_buffer(reply.body.size(), const_cast<char*>(reply.body.data()),
                                             MHD_RESPMEM_MUST_COPY);
    const int fd = open(reply.file->c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      warn("{}: cannot open the video", reply.file->string());
      return nullptr;
    }
    // libmicrohttpd sends it with sendfile and closes the descriptor with the response.
    MHD_Response* response = MHD_create_response_from_fd_at_offset64(reply.length, fd, reply.first);
    if (!response) close(fd);
    return response;
  }

  SurveyRoutes& routes_;
  web::ConnectionDeadlines& deadlines_;
  const std::size_t max_connections_;
};

}  // namespace

std::optional<std::vector<std::pair<std::int64_t, std::int64_t>>> parse_byte_ranges(std::string_view header) {
  constexpr std::string_view kUnit = "bytes=";
  if (!header.starts_with(kUnit)) return std::nullopt;
  std::vector<std::pair<std::int64_t, std::int64_t>> ranges;
  for (const std::string_view part : split(header.substr(kUnit.size()), ',')) {
    const std::string_view spec = trim(part);
    const std::size_t dash = spec.find('-');
    if (dash == std::string_view::npos) return std::nullopt;
    const auto number = [](std::string_view digits) -> std::optional<std::int64_t> {
      if (digits.empty()) return -1;
      if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
      return parse_integer(digits);
    };
    const std::optional<std::int64_t> first = number(spec.substr(0, dash)), last = number(spec.substr(dash + 1));
    if (!first || !last || (*first < 0 && *last < 0) || (*first >= 0 && *last >= 0 && *last < *first))
      return std::nullopt;
    ranges.emplace_back(*first, *last);
  }
  if (ranges.empty()) return std::nullopt;
  return ranges;
}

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
  const std::uintmax_t end =
      last < 0 ? size - 1 : std::min<std::uintmax_t>(static_cast<std::uintmax_t>(last), size - 1);
  return ByteRange{start, end - start + 1, true};
}

void ServeOptions::validate() const {
  if (test.empty()) throw UsageError("survey serve needs the test file from survey prepare (survey.json)");
  if (database.empty()) throw UsageError("survey serve needs a response database (--db responses.sqlite)");
  if (port < 0 || port > 65535) throw UsageError(fmt::format("--port {} is not a TCP port (0 to 65535)", port));
  if (host.empty()) throw UsageError("--host is empty");
  if (timeout_seconds < 1 || timeout_seconds > 3600)
    throw UsageError(fmt::format("--timeout {} is not between 1 and 3600 seconds", timeout_seconds));
  if (max_connections < 1 || max_connections > 100000)
    throw UsageError(fmt::format("--max-connections {} is not between 1 and 100000", max_connections));
}

void serve(const ServeOptions& options, const std::function<void(const std::string&)>& ready) {
  options.validate();
  Survey survey = load_survey(options.test);
  std::vector<fs::path> inputs = {options.test};
  for (const SurveyVideo& video : survey.videos) inputs.push_back(video.file);
  ensure_not_an_input(options.database, inputs);
  const auto max_connections = static_cast<unsigned>(options.max_connections);
  web::allow_descriptors(max_connections + web::kRefusalSlots + 64,
                         fmt::format("--max-connections {}", max_connections));
  web::ListeningSocket listening(options.host, options.port);
  const int port = listening.port();
  ResponseStore store = ResponseStore::open_for_test(options.database, survey, now_seconds());
  SurveyRoutes routes(std::move(survey), std::move(store));
  web::ConnectionDeadlines deadlines{std::chrono::seconds(options.timeout_seconds)};
  SurveyHttp http(routes, deadlines, max_connections);
  const web::BlockedStopSignals stop_signals;

  const web::DaemonSettings settings =
      web::settings_for(http, deadlines, kServerThreads, static_cast<unsigned>(max_connections),
                        static_cast<unsigned>(options.timeout_seconds));
  MHD_Daemon* daemon = web::start_daemon(listening, options.host, settings);
  ready(web::server_url(options.host, port));
  stop_signals.wait();
  // No new connections; the requests being answered finish (an answer is committed before its
  // reply is queued, so none is lost either way), then every connection is closed.
  const int listener = MHD_quiesce_daemon(daemon);
  const Clock::time_point give_up = Clock::now() + std::chrono::seconds(2);
  while (deadlines.answering_count() > 0 && Clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  MHD_stop_daemon(daemon);
  if (listener >= 0) ::close(listener);
}

}  // namespace lipmotion::survey
