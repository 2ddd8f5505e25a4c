// The page's files, embedded in the program when it is built (src/serve/assets/, see
// embed_assets.cmake): the server answers from these and from nothing on the machine's disks.
#pragma once

#include <string_view>

namespace lipmotion::serve {

struct Asset {
  std::string_view path;  // "/", "/app.js" …
  std::string_view content_type;
  std::string_view body;
};

// The asset served at `path`, or nullptr.
const Asset* find_asset(std::string_view path);

}  // namespace lipmotion::serve
