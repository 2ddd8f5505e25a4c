#include "web/request_checks.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

#include "core/text.hpp"

namespace lipmotion::web {

bool is_token(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
  });
}

std::optional<Refusal> refuse_headers(std::span<const std::pair<std::string, std::string>> headers,
                                      std::uint64_t max_body) {
  std::size_t lengths = 0, encodings = 0, hosts = 0, bad_names = 0;
  std::string_view length;
  for (const auto& [key, value] : headers) {
    const std::string name = to_lower(key);
    if (name == "content-length") {
      ++lengths;
      length = value;
    }
    encodings += name == "transfer-encoding";
    hosts += name == "host";
    bad_names += !is_token(name);
  }
  if (hosts != 1) return Refusal{400, "A request names its host once."};
  if (bad_names > 0) return Refusal{400, "A header's name is malformed."};
  if (lengths > 1 || (lengths == 1 && encodings > 0)) return Refusal{400, "The request's length is ambiguous."};
  if (encodings > 0) return Refusal{411, "The request must state its length."};
  if (lengths == 1) {
    const std::optional<std::int64_t> bytes = parse_integer(length);
    if (!bytes || *bytes < 0) return Refusal{400, "The request's length is not a number."};
    if (static_cast<std::uint64_t>(*bytes) > max_body) return Refusal{413, "The request is too large."};
  }
  return std::nullopt;
}

std::optional<Refusal> check_request_headers(MHD_Connection* connection, std::uint64_t max_body) {
  std::vector<std::pair<std::string, std::string>> headers;
  MHD_get_connection_values(
      connection, MHD_HEADER_KIND,
      [](void* context, MHD_ValueKind, const char* key, const char* value) {
        static_cast<std::vector<std::pair<std::string, std::string>>*>(context)->emplace_back(key, value ? value : "");
        return MHD_YES;
      },
      &headers);
  return refuse_headers(headers, max_body);
}

std::string request_header(MHD_Connection* connection, const char* name) {
  const char* value = MHD_lookup_connection_value(connection, MHD_HEADER_KIND, name);
  return value ? value : "";
}

}  // namespace lipmotion::web
