// Text inside XML or HTML markup: the five characters that could end a text or an attribute value
// (& < > " ') written as entities, so any string (a file name, a participant's URL) is safe in
// element content and in a double- or single-quoted attribute.
#pragma once

#include <string>
#include <string_view>

namespace lipmotion {

std::string escape_markup(std::string_view text);

}  // namespace lipmotion
