// `survey serve`: the test on the web (libmicrohttpd, event-driven: a slow or idle client costs a
// socket and a bounded buffer, never a thread). Routes:
//   GET  /                 instructions and a start button (and a link back into an unfinished
//                          session, from the browser's cookie)
//   POST /start            a new participant: their design is drawn and stored, a random token
//                          names them (in their URLs and a cookie); 303 to their first pair
//   GET  /p/TOKEN/K        pair K of the session (redirects to the session's current pair)
//   POST /p/TOKEN/K        the answer (form field choice=left|right|undecided); 303 onwards.
//                          404 unknown participant, 409 a pair already answered or not yet
//                          reached, 400 a malformed answer, 413 a body over 4 KiB
//   GET  /p/TOKEN/done     thanks
//   GET  /v/ID             a video by its opaque id (HTTP range requests for seeking)
// Malformed requests get an error status and a short page; the server keeps running. Bounds (see
// docs/SURVEY.md): a request must arrive whole within `timeout_seconds` of the connection opening
// or of the previous response; a connection silent that long is closed; beyond `max_connections`
// a new request gets 503; a request's line and headers together must fit the connection's buffer
// (431 otherwise); a body must state its length (411 for a chunked one) and be at most 4 KiB (413),
// both refused before the body is read; duplicate Content-Length, Content-Length with
// Transfer-Encoding, a missing Host, header names that are not tokens and header lines without a
// colon are 400; a request line that is not HTTP closes the connection.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace lipmotion::survey {

struct ServeOptions {
  std::filesystem::path test;      // survey.json (or its folder) from `survey prepare`
  std::filesystem::path database;  // created when missing
  std::string host = "127.0.0.1";  // 0.0.0.0 to accept participants from other machines
  int port = 8080;                 // 0: any free port (the URL printed says which)
  int timeout_seconds = 10;        // per request (arriving whole) and per silent connection
  int max_connections = 512;       // open at once; requests beyond get 503
  void validate() const;
};

// An HTTP Range header's value ("bytes=0-99, 200-", RFC 7233) as (first, last) pairs, −1 for a
// missing number; nullopt when it is not a byte range set (answered 416, as before).
std::optional<std::vector<std::pair<std::int64_t, std::int64_t>>> parse_byte_ranges(std::string_view header);

// The bytes of a file that an HTTP Range header asks for (RFC 7233), given as (first, last)
// pairs with −1 for a missing end ("bytes=100-" is (100, −1), "bytes=-100" is (−1, 100)).
// One range is clamped to the file; several are answered with the whole file, which the RFC
// allows; nullopt when the range is unsatisfiable (416).
struct ByteRange {
  std::uintmax_t first = 0, length = 0;
  bool partial = false;  // a 206 answer
};
std::optional<ByteRange> resolve_byte_range(std::span<const std::pair<std::int64_t, std::int64_t>> ranges,
                                            std::uintmax_t size);

// Serves until SIGINT or SIGTERM, then finishes the requests in progress, closes the database
// and returns. `ready` is called with the URL once the server accepts connections.
void serve(const ServeOptions& options, const std::function<void(const std::string& url)>& ready);

}  // namespace lipmotion::survey
