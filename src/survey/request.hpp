// The survey server's reading of a request, apart from its HTTP framing (libmicrohttpd's): the
// route a method and path ask for, what the headers alone refuse, the answer in a form body and
// the session's cookie. Pure functions of the request's text, so that they are fuzzed without
// sockets (fuzz/survey_entry_points.cpp); survey/server.cpp answers with them.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "survey/store.hpp"

namespace lipmotion::survey {

inline constexpr std::size_t kMaxRequestBody = 4096;  // an answer is a few bytes
inline constexpr std::string_view kSessionCookie = "lipmotion_survey";

struct Route {
  enum class Kind { start_page, start, pair_page, answer, done, video, not_found };
  Kind kind = Kind::not_found;
  std::string token;  // the participant's, 32 hex digits (pair_page, answer, done)
  std::string pair;   // the pair's number as given, 1 to 6 digits (pair_page, answer)
  std::string video;  // the video's opaque id, 16 hex digits (video)
};

// GET (or HEAD) /, POST /start, GET|POST /p/TOKEN/K, GET /p/TOKEN/done, GET /v/ID; anything else
// is not_found.
Route route_of(std::string_view method, std::string_view path);

// The answer of a POSTed form (application/x-www-form-urlencoded, one field choice=left|right|
// undecided); nullopt for any other body.
std::optional<Choice> answer_choice(std::string_view content_type, std::string_view body);

// The session token in a Cookie header's value, when it holds the survey's cookie.
std::optional<std::string> session_cookie(std::string_view cookie_header);

}  // namespace lipmotion::survey
