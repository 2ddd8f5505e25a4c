// speaker.json, the manifest of a speaker folder (docs/SPEAKERS.md): which files are its models
// (what core/speaker_locator.hpp reads), their SHA-256 checksums, the clips it was built from with
// their checksums, roles and problems, the options, lipmotion's version and the held-out figures.
// Written last, so a folder with a manifest is a finished speaker.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dynamics/model.hpp"
#include "speaker/build.hpp"

namespace lipmotion::speaker {

inline constexpr int kManifestVersion = 1;

struct ManifestClip {
  std::string id;
  std::filesystem::path media, transcript;
  std::string role, media_sha256, transcript_sha256;
  bool used = false;
  std::string problem;
};

struct ManifestInputs {
  std::vector<ManifestClip> clips;
  std::vector<dynamics::ModelKind> models;
  std::vector<HeldOutFigures> held_out;
  nlohmann::json options;
};

nlohmann::json held_out_json(const HeldOutFigures& figures);

// The files a speaker keeps beside its face model when the build could learn them: the mouth
// calibration (for the exports), the head motion and the blinks (for animate), named as their
// readers look for them. A speaker without them still animates, with a still head, open eyes and
// no exports.
std::vector<std::filesystem::path> face_extra_files(const std::filesystem::path& face_model);

// Writes SPEAKER_DIR/speaker.json atomically; the model files must already be there. The face
// extras present are listed under "models" ("mouth_calibration", "head_motion", "blinks") with
// checksums.
void write_manifest(const std::filesystem::path& speaker_dir, const ManifestInputs& inputs);

}  // namespace lipmotion::speaker
