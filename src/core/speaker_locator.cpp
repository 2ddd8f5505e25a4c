#include "core/speaker_locator.hpp"

#include <cstdlib>
#include <fstream>
#include <optional>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace lipmotion {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kDefaultDynamics = "dpds";

std::optional<fs::path> running_executable() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (error) return std::nullopt;
  return exe;
}

bool is_speaker_dir(const fs::path& dir) {
  std::error_code error;
  return fs::is_directory(dir, error) &&
         (fs::exists(dir / kSpeakerManifest, error) || fs::exists(dir / "face.aam", error) ||
          fs::exists(dir / "aligner.hmm", error));
}

// The "models" object of the speaker's manifest, or null when it has no manifest.
nlohmann::json manifest_models(const fs::path& speaker_dir) {
  const fs::path manifest = speaker_dir / kSpeakerManifest;
  std::ifstream in(manifest);
  if (!in) return nullptr;
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("not a speaker manifest (invalid JSON: {})", e.what()), manifest);
  }
  if (!document.is_object() || !document.contains("models") || !document["models"].is_object())
    throw Error("not a speaker manifest (no \"models\" object)", manifest);
  return document["models"];
}

std::string manifest_string(const nlohmann::json& object, std::string_view key, const fs::path& speaker_dir) {
  const auto it = object.find(key);
  if (it == object.end()) return {};
  if (!it->is_string()) throw Error(fmt::format("\"{}\" is not a file name", key), speaker_dir / kSpeakerManifest);
  return it->get<std::string>();
}

// A model file named by a manifest stays inside its speaker folder.
fs::path inside(const fs::path& speaker_dir, const std::string& name) {
  const fs::path relative(name);
  if (name.empty() || relative.is_absolute() || name.find("..") != std::string::npos)
    throw Error(fmt::format("model file \"{}\" is not a file name inside the speaker folder", name),
                speaker_dir / kSpeakerManifest);
  return speaker_dir / relative;
}

std::string_view model_description(SpeakerModel model) {
  switch (model) {
    case SpeakerModel::aligner:
      return "aligner";
    case SpeakerModel::face:
      return "face model";
    case SpeakerModel::dynamics:
      return "dynamics model";
    case SpeakerModel::adaptation_prior:
      return "aligner prior";
  }
  return "model";
}

bool names_a_kind(const fs::path& given) {
  const std::string text = given.string();
  return !text.empty() && text.find('/') == std::string::npos && text.find('.') == std::string::npos;
}

}  // namespace

std::vector<fs::path> default_speaker_candidates() {
  std::vector<fs::path> places;
  if (const auto exe = running_executable())
    places.push_back(exe->parent_path().parent_path() / "share" / "lipmotion" / "speakers" / "default");
  places.emplace_back(fs::path(LIPMOTION_SOURCE_SPEAKER));
  return places;
}

fs::path find_shipped_speaker() {
  std::string looked;
  for (const fs::path& place : default_speaker_candidates()) {
    if (is_speaker_dir(place)) return place;
    looked += (looked.empty() ? "" : ", ") + place.string();
  }
  throw Error(fmt::format("no shipped speaker found (looked in {})", looked));
}

fs::path find_speaker(const fs::path& requested) {
  if (!requested.empty()) {
    if (!is_speaker_dir(requested))
      throw Error("not a speaker folder (no speaker.json, face.aam or aligner.hmm in it)", requested);
    return requested;
  }
  if (const char* env = std::getenv(kSpeakerEnvironmentVariable.data()); env != nullptr && *env != '\0') {
    if (!is_speaker_dir(env))
      throw Error(fmt::format("{} names no speaker folder (no speaker.json, face.aam or aligner.hmm in it)",
                              kSpeakerEnvironmentVariable),
                  env);
    return env;
  }
  try {
    return find_shipped_speaker();
  } catch (const Error& e) {
    throw Error(
        fmt::format("no speaker found: give --speaker DIR or set {} ({})", kSpeakerEnvironmentVariable, e.what()));
  }
}

fs::path speaker_model_file(const fs::path& speaker_dir, SpeakerModel model, std::string_view dynamics_kind) {
  const nlohmann::json models = manifest_models(speaker_dir);
  fs::path file;
  switch (model) {
    case SpeakerModel::aligner:
    case SpeakerModel::face: {
      const std::string_view key = model == SpeakerModel::aligner ? "aligner" : "face";
      const std::string named = models.is_null() ? std::string() : manifest_string(models, key, speaker_dir);
      file = named.empty() ? speaker_dir / (model == SpeakerModel::aligner ? "aligner.hmm" : "face.aam")
                           : inside(speaker_dir, named);
      break;
    }
    case SpeakerModel::adaptation_prior: {
      const std::string named =
          models.is_null() ? std::string() : manifest_string(models, "adaptation_prior", speaker_dir);
      file = named.empty() ? speaker_dir / "aligner_free.hmm" : inside(speaker_dir, named);
      std::error_code error;
      if (!fs::is_regular_file(file, error)) return speaker_model_file(speaker_dir, SpeakerModel::aligner);
      break;
    }
    case SpeakerModel::dynamics: {
      std::string kind(dynamics_kind);
      if (kind.empty() && !models.is_null()) kind = manifest_string(models, "default_dynamics", speaker_dir);
      if (kind.empty()) kind = kDefaultDynamics;
      std::string named;
      if (!models.is_null() && models.contains("dynamics")) {
        if (!models["dynamics"].is_object())
          throw Error("\"dynamics\" is not an object of kind: file", speaker_dir / kSpeakerManifest);
        named = manifest_string(models["dynamics"], kind, speaker_dir);
      }
      file = named.empty() ? speaker_dir / (kind + ".json") : inside(speaker_dir, named);
      break;
    }
  }
  std::error_code error;
  if (!fs::is_regular_file(file, error))
    throw Error(
        fmt::format("the speaker has no {} ({} is missing)", model_description(model), file.filename().string()),
        speaker_dir);
  return file;
}

fs::path resolve_model(const fs::path& given, const fs::path& speaker, SpeakerModel model) {
  std::error_code error;
  if (!given.empty() && (model != SpeakerModel::dynamics || fs::exists(given, error) || !names_a_kind(given)))
    return given;
  return speaker_model_file(find_speaker(speaker), model, given.string());
}

}  // namespace lipmotion
