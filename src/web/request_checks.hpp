// The checks on a request's headers that both web servers make before reading a body: each of
// them would let a proxy in front and the server disagree on where a request ends, or let a body
// arrive that is refused only after it was read.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include <microhttpd.h>

namespace lipmotion::web {

// An HTTP token (RFC 7230): what a header's name must be.
bool is_token(std::string_view name);

struct Refusal {
  int status = 400;
  std::string text;  // one sentence for the visitor
};

// Exactly one Host, header names that are tokens, at most one Content-Length (a number, not with
// Transfer-Encoding), no chunked body (411: libmicrohttpd can refuse a body only before reading
// it), and a body of at most `max_body` bytes (413); else (400) a refusal. A pure function of the
// headers (name, value), so that it is fuzzed without sockets.
std::optional<Refusal> refuse_headers(std::span<const std::pair<std::string, std::string>> headers,
                                      std::uint64_t max_body);

// refuse_headers() on a connection's request headers.
std::optional<Refusal> check_request_headers(MHD_Connection* connection, std::uint64_t max_body);

// The value of a request header, or "" when it is missing.
std::string request_header(MHD_Connection* connection, const char* name);

}  // namespace lipmotion::web
