#include "web/request_checks.hpp"

#include <algorithm>
#include <cctype>

#include "core/text.hpp"

namespace lipmotion::web {

bool is_token(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
  });
}

std::optional<Refusal> check_request_headers(MHD_Connection* connection, std::uint64_t max_body) {
  struct Counts {
    std::size_t lengths = 0, encodings = 0, hosts = 0, bad_names = 0;
  } counts;
  MHD_get_connection_values(
      connection, MHD_HEADER_KIND,
      [](void* context, MHD_ValueKind, const char* key, const char*) {
        auto& n = *static_cast<Counts*>(context);
        const std::string name = to_lower(key);
        n.lengths += name == "content-length";
        n.encodings += name == "transfer-encoding";
        n.hosts += name == "host";
        n.bad_names += !is_token(name);
        return MHD_YES;
      },
      &counts);
  if (counts.hosts != 1) return Refusal{400, "A request names its host once."};
  if (counts.bad_names > 0) return Refusal{400, "A header's name is malformed."};
  if (counts.lengths > 1 || (counts.lengths == 1 && counts.encodings > 0))
    return Refusal{400, "The request's length is ambiguous."};
  if (counts.encodings > 0) return Refusal{411, "The request must state its length."};
  const char* length = MHD_lookup_connection_value(connection, MHD_HEADER_KIND, "Content-Length");
  if (length) {
    const std::optional<std::int64_t> bytes = parse_integer(length);
    if (!bytes || *bytes < 0) return Refusal{400, "The request's length is not a number."};
    if (static_cast<std::uint64_t>(*bytes) > max_body) return Refusal{413, "The request is too large."};
  }
  return std::nullopt;
}

std::string request_header(MHD_Connection* connection, const char* name) {
  const char* value = MHD_lookup_connection_value(connection, MHD_HEADER_KIND, name);
  return value ? value : "";
}

}  // namespace lipmotion::web
