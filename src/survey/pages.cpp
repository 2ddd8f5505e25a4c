#include "survey/pages.hpp"

#include <fmt/format.h>

#include "core/markup.hpp"

namespace lipmotion::survey {
namespace {

constexpr const char* kStyle = R"css(
body { font-family: system-ui, sans-serif; margin: 0; background: #f4f4f4; color: #222; }
main { max-width: 1100px; margin: 0 auto; padding: 1.5em; }
h1 { font-size: 1.5em; }
p { line-height: 1.5; max-width: 46em; }
.progress { font-weight: bold; color: #555; }
.pair { display: flex; gap: 1.5em; justify-content: center; flex-wrap: wrap; }
figure { margin: 0; flex: 1 1 420px; max-width: 520px; text-align: center; }
video { width: 100%; background: #000; border-radius: 4px; }
figcaption { margin-top: 0.3em; font-weight: bold; }
form.answer { display: flex; gap: 1em; justify-content: center; margin-top: 1.5em; flex-wrap: wrap; }
button, .button { font-size: 1.05em; padding: 0.7em 1.4em; border: 1px solid #446; border-radius: 4px;
  background: #fff; color: #223; cursor: pointer; text-decoration: none; display: inline-block; }
button:hover, .button:hover { background: #dde4f0; }
button.undecided { color: #555; }
)css";

std::string document(std::string_view title, std::string_view body) {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n<main>\n{}</main>\n</body>\n</html>\n",
      escape_markup(title), kStyle, body);
}

std::string video_element(std::string_view id, const std::string& url, const std::string& type) {
  return fmt::format(
      "<video id=\"{}\" controls preload=\"auto\" playsinline>"
      "<source src=\"{}\" type=\"{}\">Your browser cannot play this video.</video>",
      id, escape_markup(url), escape_markup(type));
}

}  // namespace

std::string pair_url(std::string_view token, std::size_t pair) { return fmt::format("/p/{}/{}", token, pair); }
std::string done_url(std::string_view token) { return fmt::format("/p/{}/done", token); }

std::string start_page(std::size_t pairs, const std::optional<std::string>& resume_url) {
  std::string body = fmt::format(
      "<h1>Which video is real?</h1>\n"
      "<p>You will see {} pairs of short videos of a person speaking. Every video has the original sound, "
      "and each video is either <strong>real</strong> or <strong>artificial</strong>.</p>\n"
      "<p>For each pair, watch both videos (as often as you like), then choose the one you think is the real "
      "video. If you cannot tell, choose <em>I cannot decide</em>. There are no trick questions and no time "
      "limit; your answer to a pair cannot be changed afterwards.</p>\n",
      pairs);
  if (resume_url)
    body += fmt::format("<p><a class=\"button\" href=\"{}\">Continue where you left off</a></p>\n",
                        escape_markup(*resume_url));
  body += "<form method=\"post\" action=\"/start\"><button type=\"submit\">Start the test</button></form>\n";
  return document("Which video is real?", body);
}

std::string pair_page(const PairPage& page) {
  const std::string body = fmt::format(
      "<p class=\"progress\">Pair {pair} of {pairs}</p>\n"
      "<div class=\"pair\">\n"
      "<figure>{left}<figcaption>Left</figcaption></figure>\n"
      "<figure>{right}<figcaption>Right</figcaption></figure>\n"
      "</div>\n"
      "<form class=\"answer\" method=\"post\" action=\"{action}\">\n"
      "<button type=\"submit\" name=\"choice\" value=\"left\">The left video is real</button>\n"
      "<button type=\"submit\" name=\"choice\" value=\"undecided\" class=\"undecided\">I cannot decide</button>\n"
      "<button type=\"submit\" name=\"choice\" value=\"right\">The right video is real</button>\n"
      "</form>\n",
      fmt::arg("pair", page.pair), fmt::arg("pairs", page.pairs),
      fmt::arg("left", video_element("left", page.left_video_url, page.left_type)),
      fmt::arg("right", video_element("right", page.right_video_url, page.right_type)),
      fmt::arg("action", escape_markup(pair_url(page.token, page.pair))));
  return document(fmt::format("Pair {} of {}", page.pair, page.pairs), body);
}

std::string done_page(std::size_t pairs) {
  return document(
      "Thank you",
      fmt::format("<h1>Thank you</h1>\n<p>All {} answers are recorded. You may close this page.</p>\n", pairs));
}

std::string message_page(std::string_view title, std::string_view text, std::string_view link_url,
                         std::string_view link_text) {
  std::string body = fmt::format("<h1>{}</h1>\n<p>{}</p>\n", escape_markup(title), escape_markup(text));
  if (!link_url.empty())
    body += fmt::format("<p><a class=\"button\" href=\"{}\">{}</a></p>\n", escape_markup(link_url),
                        escape_markup(link_text));
  return document(title, body);
}

}  // namespace lipmotion::survey
