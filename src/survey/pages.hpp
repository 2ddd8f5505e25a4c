// The test's web pages: plain HTML with inline CSS, no script, nothing fetched from elsewhere (the
// test runs offline). They name the videos only by their opaque ids and say nothing of how a
// video was made: the participant cannot tell the methods apart but by watching.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace lipmotion::survey {

// The paper's instructions ("the videos are either real or artificial; choose the real one, or
// say that you cannot decide") and a button that starts a session; with `resume_url`, a link to
// the unfinished session of this browser.
std::string start_page(std::size_t pairs, const std::optional<std::string>& resume_url);

struct PairPage {
  std::string token;  // the participant's
  std::size_t pair = 0, pairs = 0;
  std::string left_video_url, right_video_url;
  std::string left_type, right_type;  // MIME types
};
// "Pair 3 of 12", the two videos side by side and the three answers, posted to the pair's URL.
std::string pair_page(const PairPage& page);

std::string done_page(std::size_t pairs);

// A page for an error status: what went wrong and a link to go on with (may be empty).
std::string message_page(std::string_view title, std::string_view text, std::string_view link_url = {},
                         std::string_view link_text = {});

// The URLs of a session's pages.
std::string pair_url(std::string_view token, std::size_t pair);
std::string done_url(std::string_view token);

}  // namespace lipmotion::survey
