#include "serve/uploads.hpp"

#include <unistd.h>

#include <algorithm>
#include <random>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/log.hpp"
#include "synth/animate.hpp"

namespace lipmotion::serve {
namespace fs = std::filesystem;
namespace {

std::string random_id() {
  std::random_device device;
  return fmt::format("{:08x}{:08x}", device(), device());
}

fs::path make_root() {
  fs::path root = fs::temp_directory_path() / fmt::format("lipmotion-serve-{}-{}", getpid(), random_id());
  fs::create_directories(root);
  fs::permissions(root, fs::perms::owner_all, fs::perm_options::replace);
  return root;
}

bool is_hex_id(std::string_view id) {
  return id.size() == 16 && id.find_first_not_of("0123456789abcdef") == std::string_view::npos;
}

}  // namespace

Uploads::Uploads(fs::path speaker) : speaker_(std::move(speaker)), root_(make_root()) {}

Uploads::~Uploads() {
  std::error_code ignored;
  fs::remove_all(root_, ignored);
}

std::optional<fs::path> Uploads::begin() {
  std::lock_guard lock(mutex_);
  if (busy_) return std::nullopt;
  busy_ = true;
  const fs::path folder = root_ / fmt::format("upload-{}", next_folder_++);
  fs::create_directories(folder);
  return folder;
}

void Uploads::abandon(const fs::path& folder) {
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  std::lock_guard lock(mutex_);
  busy_ = false;
}

std::string Uploads::animate(const fs::path& folder) {
  const std::string id = random_id();
  const fs::path result = root_ / id;
  try {
    fs::create_directories(result);
    synth::AnimateOptions options;
    options.audio = folder / kRecordingName;
    options.speaker = speaker_;
    options.video_output = result / "face.mp4";
    options.exports.cues = result / "cues.tsv";
    options.exports.visemes = result / "visemes.csv";
    options.exports.blendshapes = result / "blendshapes.csv";
    const synth::AnimateReport report = synth::animate(options);
    info("upload {}: {:.1f} s of speech, {} frames", id, report.speech_seconds, report.frames);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(result, ignored);
    abandon(folder);
    throw;
  }
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  std::lock_guard lock(mutex_);
  busy_ = false;
  results_.push_back(id);
  if (results_.size() > kKeptResults) {
    fs::remove_all(root_ / results_.front(), ignored);
    results_.erase(results_.begin());
  }
  return id;
}

std::optional<fs::path> Uploads::find(std::string_view id, std::string_view name) const {
  if (!is_hex_id(id)) return std::nullopt;
  const bool known_name = std::any_of(std::begin(kResultFiles), std::end(kResultFiles),
                                      [&](const ResultFile& f) { return f.name == name; });
  if (!known_name) return std::nullopt;
  std::lock_guard lock(mutex_);
  if (std::find(results_.begin(), results_.end(), id) == results_.end()) return std::nullopt;
  return root_ / std::string(id) / std::string(name);
}

}  // namespace lipmotion::serve
