// Small text helpers shared by every file reader: strict number parsing, splitting, reading files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion {

std::string_view trim(std::string_view s);
std::vector<std::string_view> split(std::string_view s, char sep);
// Splits on runs of blanks (spaces, tabs).
std::vector<std::string_view> split_whitespace(std::string_view s);
std::string to_lower(std::string_view s);
std::string to_upper(std::string_view s);
bool starts_with_ignoring_case(std::string_view s, std::string_view prefix);

// Whole-string parses: nullopt unless all of `s` (blanks trimmed) is one finite number.
std::optional<double> parse_number(std::string_view s);
std::optional<std::int64_t> parse_integer(std::string_view s);

// The whole file; Error naming the file when it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);
// Throws Error unless `path` is an existing, readable regular file.
void require_readable_file(const std::filesystem::path& path);

}  // namespace lipmotion
