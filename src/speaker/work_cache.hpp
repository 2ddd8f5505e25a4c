// The work cache of a speaker build: each step's output is kept with a key, the JSON of everything
// it was made from (its inputs' checksums, the options, lipmotion's version). A step whose output
// is there with the same key is not redone, so a killed build resumes where it stopped and a build
// given more clips redoes only what the new clips change. The key is written after the output, so
// an output without its key (a build killed between the two) is made again.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace lipmotion::speaker {

// OUTPUT.key beside the output.
std::filesystem::path key_path_for(const std::filesystem::path& output);

// True when `output` exists and its key file holds `key`.
bool is_fresh(const std::filesystem::path& output, const nlohmann::json& key);

// Records that `output` (already written) was made from `key`.
void record_key(const std::filesystem::path& output, const nlohmann::json& key);

}  // namespace lipmotion::speaker
