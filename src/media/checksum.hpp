// SHA-256 of a file's bytes (FFmpeg's libavutil implementation), as 64 lowercase hex digits: the
// identity of an input or a model in a speaker's manifest and its work cache.
#pragma once

#include <filesystem>
#include <string>

namespace lipmotion::media {

// Error naming the file when it cannot be read.
std::string sha256_of_file(const std::filesystem::path& path);

}  // namespace lipmotion::media
