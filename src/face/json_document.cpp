#include "face/json_document.hpp"

#include <string>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::face {

nlohmann::json read_json_document(const std::filesystem::path& path, std::string_view format, std::string_view kind,
                                  int version) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("not a {} file: {}", kind, shorten(e.what())), path);
  }
  if (!j.is_object() || j.value("format", std::string()) != format)
    throw Error(fmt::format("not a {} file (format must be \"{}\")", kind, format), path);
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != version)
    throw Error(fmt::format("unsupported {} version (this lipmotion reads version {})", kind, version), path);
  return j;
}

}  // namespace lipmotion::face
