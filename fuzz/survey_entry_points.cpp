// The survey server's reading of a request (survey/request.hpp, survey/server.hpp), fed the
// request as text: "METHOD PATH" on the first line, header lines "Name: value" up to an empty
// line, then the body. The HTTP framing itself is libmicrohttpd's; what the server makes of the
// parts is fuzzed here, without sockets (tests/survey/limits_test.cpp sends mutated requests
// through real ones).
#include "fuzz/fuzz_support.hpp"

#include <string>
#include <utility>
#include <vector>

#include "core/text.hpp"
#include "survey/request.hpp"
#include "survey/server.hpp"
#include "web/request_checks.hpp"

namespace lipmotion::fuzz {
namespace {

constexpr std::uintmax_t kVideoBytes = 100000;  // the size of the video a Range asks of

struct RequestText {
  std::string method, path;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
  std::string header(std::string_view name) const {
    for (const auto& [key, value] : headers)
      if (to_lower(key) == to_lower(name)) return value;
    return {};
  }
};

RequestText split_request(std::string_view text) {
  RequestText request;
  const std::size_t head_end = text.find("\n\n");
  const std::string_view head = text.substr(0, head_end);
  if (head_end != std::string_view::npos) request.body = std::string(text.substr(head_end + 2));
  const std::vector<std::string_view> lines = split(head, '\n');
  const std::vector<std::string_view> first = split(lines.front(), ' ');
  request.method = std::string(first.front());
  if (first.size() > 1) request.path = std::string(first[1]);
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::size_t colon = lines[l].find(':');
    request.headers.emplace_back(
        std::string(lines[l].substr(0, colon)),
        colon == std::string_view::npos ? std::string() : std::string(trim(lines[l].substr(colon + 1))));
  }
  return request;
}

bool all_lower_hex(std::string_view text) {
  return text.find_first_not_of("0123456789abcdef") == std::string_view::npos;
}

void check_route(const survey::Route& route) {
  using Kind = survey::Route::Kind;
  const bool participant = route.kind == Kind::pair_page || route.kind == Kind::answer || route.kind == Kind::done;
  if (participant != (route.token.size() == 32) || !all_lower_hex(route.token))
    throw Violation("a route with a participant token that is not 32 hex digits");
  const bool pair = route.kind == Kind::pair_page || route.kind == Kind::answer;
  if (pair != !route.pair.empty() || route.pair.size() > 6 ||
      route.pair.find_first_not_of("0123456789") != std::string::npos)
    throw Violation("a route with a pair that is not 1 to 6 digits");
  if ((route.kind == Kind::video) != (route.video.size() == 16) || !all_lower_hex(route.video))
    throw Violation("a video route whose id is not 16 hex digits");
}

void check_range(const std::string& header) {
  if (header.empty()) return;
  const auto ranges = survey::parse_byte_ranges(header);
  if (!ranges) return;
  const std::optional<survey::ByteRange> range = survey::resolve_byte_range(*ranges, kVideoBytes);
  if (range && (range->first > kVideoBytes || range->length > kVideoBytes - range->first ||
                (range->partial && range->length == 0)))
    throw Violation("a byte range outside the file");
}

}  // namespace

void fuzz_survey_request(std::span<const std::uint8_t> input) {
  const RequestText request =
      split_request(std::string_view(reinterpret_cast<const char*>(input.data()), input.size()));
  check_route(survey::route_of(request.method, request.path));
  if (const auto refused = web::refuse_headers(request.headers, survey::kMaxRequestBody); refused) {
    if (refused->status != 400 && refused->status != 411 && refused->status != 413)
      throw Violation("a refusal with status " + std::to_string(refused->status));
  } else if (request.body.size() > survey::kMaxRequestBody &&
             request.header("Content-Length") == std::to_string(request.body.size())) {
    throw Violation("a body over the limit that says its length is not refused");
  }
  survey::answer_choice(request.header("Content-Type"), request.body);
  if (const auto token = survey::session_cookie(request.header("Cookie")); token && token->size() > input.size())
    throw Violation("a cookie token longer than the request");
  check_range(request.header("Range"));
}

}  // namespace lipmotion::fuzz
