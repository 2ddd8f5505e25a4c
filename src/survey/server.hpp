// `survey serve`: the test on the web (cpp-httplib). Routes:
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
// Malformed requests get an error status and a short page; the server keeps running.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>

namespace lipmotion::survey {

struct ServeOptions {
  std::filesystem::path test;      // survey.json (or its folder) from `survey prepare`
  std::filesystem::path database;  // created when missing
  std::string host = "127.0.0.1";  // 0.0.0.0 to accept participants from other machines
  int port = 8080;                 // 0: any free port (the URL printed says which)
  void validate() const;
};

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
