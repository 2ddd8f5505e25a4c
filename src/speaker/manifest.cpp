#include "speaker/manifest.hpp"

#include "core/atomic_file.hpp"
#include "core/speaker_locator.hpp"
#include "export/mouth_calibration.hpp"
#include "face/blink_model.hpp"
#include "face/head_motion.hpp"
#include "media/checksum.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
using Json = nlohmann::json;

Json held_out_json(const HeldOutFigures& f) {
  return Json{{"model", f.model},
              {"clips", f.clips},
              {"frames", f.frames},
              {"l1", f.l1},
              {"relative_l1", f.relative_l1},
              {"rms", f.rms},
              {"velocity_ratio", f.velocity_ratio},
              {"acceleration_ratio", f.acceleration_ratio},
              {"correlation", f.correlation}};
}

std::vector<fs::path> face_extra_files(const fs::path& face_model) {
  return {exports::calibration_file_for(face_model), face::head_motion_path_for(face_model),
          face::blinks_path_for(face_model)};
}

void write_manifest(const fs::path& speaker_dir, const ManifestInputs& inputs) {
  Json models{{"aligner", "aligner.hmm"}, {"face", "face.aam"}, {"dynamics", Json::object()}};
  Json checksums = Json::object();
  std::vector<std::string> files{"aligner.hmm", "face.aam"};
  for (const dynamics::ModelKind kind : inputs.models) {
    const std::string name(dynamics::kind_name(kind));
    models["dynamics"][name] = name + ".json";
    files.push_back(name + ".json");
  }
  models["default_dynamics"] = dynamics::kind_name(inputs.models.front());
  const std::vector<fs::path> extras = face_extra_files(speaker_dir / "face.aam");
  for (const auto& [name, file] :
       {std::pair{"mouth_calibration", extras[0]}, std::pair{"head_motion", extras[1]}, std::pair{"blinks", extras[2]}})
    if (fs::exists(file)) {
      models[name] = file.filename().string();
      files.push_back(file.filename().string());
    }
  for (const std::string& file : files) checksums[file] = media::sha256_of_file(speaker_dir / file);
  Json clips = Json::array();
  for (const ManifestClip& clip : inputs.clips) {
    Json entry{{"id", clip.id},
               {"media", clip.media.string()},
               {"media_sha256", clip.media_sha256},
               {"role", clip.role},
               {"used", clip.used}};
    if (!clip.transcript.empty()) {
      entry["transcript"] = clip.transcript.string();
      entry["transcript_sha256"] = clip.transcript_sha256;
    }
    if (!clip.problem.empty()) entry["problem"] = clip.problem;
    clips.push_back(entry);
  }
  Json held_out = Json::array();
  for (const HeldOutFigures& figures : inputs.held_out) held_out.push_back(held_out_json(figures));
  fs::path folder = fs::absolute(speaker_dir).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();
  const Json manifest{{"format", "lipmotion-speaker"},
                      {"version", kManifestVersion},
                      {"name", folder.filename().string()},
                      {"lipmotion", LIPMOTION_VERSION},
                      {"models", models},
                      {"checksums", checksums},
                      {"options", inputs.options},
                      {"clips", clips},
                      {"held_out", held_out}};
  write_text_atomically(speaker_dir / kSpeakerManifest, manifest.dump(2) + "\n");
}

}  // namespace lipmotion::speaker
