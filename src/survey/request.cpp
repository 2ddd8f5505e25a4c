#include "survey/request.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

#include "core/text.hpp"

namespace lipmotion::survey {
namespace {

bool all_of_class(std::string_view text, int (*is_class)(int)) {
  return std::all_of(text.begin(), text.end(),
                     [is_class](char c) { return is_class(static_cast<unsigned char>(c)) != 0; });
}

int is_digit(int c) { return std::isdigit(c); }
int is_lower_hex(int c) { return std::isdigit(c) || (c >= 'a' && c <= 'f'); }

// "%41+b" -> "A b" (application/x-www-form-urlencoded); a broken escape stays as it is.
std::string form_decode(std::string_view text) {
  std::string out;
  for (std::size_t k = 0; k < text.size(); ++k) {
    if (text[k] == '+') {
      out += ' ';
    } else if (text[k] == '%' && k + 2 < text.size() && std::isxdigit(static_cast<unsigned char>(text[k + 1])) &&
               std::isxdigit(static_cast<unsigned char>(text[k + 2]))) {
      out += static_cast<char>(std::stoi(std::string(text.substr(k + 1, 2)), nullptr, 16));
      k += 2;
    } else {
      out += text[k];
    }
  }
  return out;
}

// The values of one field of a form body.
std::vector<std::string> form_values(std::string_view body, std::string_view name) {
  std::vector<std::string> values;
  for (const std::string_view field : split(body, '&')) {
    const std::size_t equals = field.find('=');
    if (form_decode(field.substr(0, equals)) == name)
      values.push_back(equals == std::string_view::npos ? std::string() : form_decode(field.substr(equals + 1)));
  }
  return values;
}

// "/p/TOKEN/REST": the token and what follows it, when the path has that form.
std::optional<std::pair<std::string_view, std::string_view>> participant_path(std::string_view path) {
  constexpr std::string_view kPrefix = "/p/";
  constexpr std::size_t kTokenLength = 32;
  if (!path.starts_with(kPrefix) || path.size() < kPrefix.size() + kTokenLength + 1) return std::nullopt;
  const std::string_view token = path.substr(kPrefix.size(), kTokenLength);
  if (!all_of_class(token, is_lower_hex) || path[kPrefix.size() + kTokenLength] != '/') return std::nullopt;
  return std::pair{token, path.substr(kPrefix.size() + kTokenLength + 1)};
}

}  // namespace

Route route_of(std::string_view method, std::string_view path) {
  using Kind = Route::Kind;
  const bool get = method == "GET" || method == "HEAD";
  const bool post = method == "POST";
  Route route;
  if (path == "/" && get)
    route.kind = Kind::start_page;
  else if (path == "/start" && post)
    route.kind = Kind::start;
  else if (const auto participant = participant_path(path)) {
    const auto& [token, rest] = *participant;
    const bool pair = !rest.empty() && rest.size() <= 6 && all_of_class(rest, is_digit);
    if (pair && (get || post)) {
      route = {get ? Kind::pair_page : Kind::answer, std::string(token), std::string(rest), {}};
    } else if (rest == "done" && get) {
      route = {Kind::done, std::string(token), {}, {}};
    }
  } else if (path.starts_with("/v/") && path.size() == 3 + 16 && all_of_class(path.substr(3), is_lower_hex) && get) {
    route = {Kind::video, {}, {}, std::string(path.substr(3))};
  }
  return route;
}

std::optional<Choice> answer_choice(std::string_view content_type, std::string_view body) {
  if (!to_lower(content_type).starts_with("application/x-www-form-urlencoded")) return std::nullopt;
  const std::vector<std::string> choices = form_values(body, "choice");
  return choices.size() == 1 ? parse_choice(choices.front()) : std::nullopt;
}

std::optional<std::string> session_cookie(std::string_view cookie_header) {
  const std::string prefix = std::string(kSessionCookie) + "=";
  for (const std::string_view part : split(cookie_header, ';'))
    if (const std::string_view pair = trim(part); pair.starts_with(prefix))
      return std::string(pair.substr(prefix.size()));
  return std::nullopt;
}

}  // namespace lipmotion::survey
