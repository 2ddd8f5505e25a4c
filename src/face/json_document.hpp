// The head our JSON model files share, {"format": "lipmotion-KIND", "version": N, …}, read once
// for every such file of the face stage (head motion, blinks).
#pragma once

#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

namespace lipmotion::face {

// The document of `path`, an object of `format` and `version`; otherwise an Error naming the file
// and, as "not a KIND file …" or "unsupported KIND version …", what is wrong (`kind` names the
// file's kind in those messages).
nlohmann::json read_json_document(const std::filesystem::path& path, std::string_view format, std::string_view kind,
                                  int version);

}  // namespace lipmotion::face
