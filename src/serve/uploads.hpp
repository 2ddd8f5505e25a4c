// Uploaded recordings and what was made of them: each upload is written to a private folder
// under the system's temporary one, animated (its phones recognised, the face generated and
// rendered with its sound, the exports written), and its results are kept under an opaque id
// for download by their fixed names. One upload is animated at a time (the work takes both
// cores); the last few results are kept; everything is removed when the server stops.
#pragma once

#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion::serve {

// The files an upload's result holds, with their MIME types.
struct ResultFile {
  std::string_view name, content_type;
};
inline constexpr ResultFile kResultFiles[] = {
    {"face.mp4", "video/mp4"},
    {"cues.tsv", "text/tab-separated-values; charset=utf-8"},
    {"visemes.csv", "text/csv; charset=utf-8"},
    {"blendshapes.csv", "text/csv; charset=utf-8"},
};

class Uploads {
 public:
  explicit Uploads(std::filesystem::path speaker);
  Uploads(const Uploads&) = delete;
  Uploads& operator=(const Uploads&) = delete;
  ~Uploads();  // removes every folder

  // A folder for a new upload's body, or nullopt while another upload is being received or
  // animated.
  std::optional<std::filesystem::path> begin();
  // Animates the recording in `folder` (from begin()) and returns the result's id; Error with
  // the cause when the recording cannot be animated. Ends the upload either way.
  std::string animate(const std::filesystem::path& folder);
  // Ends an upload that was not animated (refused, or the connection went away), removing it.
  void abandon(const std::filesystem::path& folder);
  // A result's file by id and name, or nullopt.
  std::optional<std::filesystem::path> find(std::string_view id, std::string_view name) const;

  static constexpr std::string_view kRecordingName = "recording";

 private:
  static constexpr std::size_t kKeptResults = 8;
  const std::filesystem::path speaker_;
  const std::filesystem::path root_;
  mutable std::mutex mutex_;
  bool busy_ = false;
  std::vector<std::string> results_;  // ids, oldest first
  int next_folder_ = 0;
};

}  // namespace lipmotion::serve
