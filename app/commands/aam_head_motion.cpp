// lipmotion aam head-motion POSES… -o head_motion.json: the head motion of a speaker's tracked
// clips (their *.pose.csv from aam track, or folders of them), for animate to move the head.
#include <algorithm>
#include <memory>
#include <vector>

#include "command.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "face/head_motion.hpp"

namespace lipmotion::cli {
namespace {

namespace fs = std::filesystem;

// The pose files given, a folder standing for every *.pose.csv in it (sorted).
std::vector<fs::path> pose_files(const std::vector<fs::path>& given) {
  std::vector<fs::path> files;
  for (const fs::path& path : given) {
    if (!fs::is_directory(path)) {
      files.push_back(path);
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& entry : fs::directory_iterator(path))
      if (entry.path().filename().string().ends_with(".pose.csv")) found.push_back(entry.path());
    if (found.empty()) throw Error("no *.pose.csv in this folder", path);
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

Runner setup(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<fs::path>>();
  auto output = std::make_shared<fs::path>();
  auto fps = std::make_shared<std::string>("25");
  app.footer(
      "Learns small head motion (scale, rotation, translation about each clip's mean pose, one AR(2) process each)\n"
      "from the poses aam track wrote. Put it beside the speaker's face model as head_motion.json: animate then\n"
      "moves the head the way the speaker's did (--still-head keeps it still). Give it training clips only.");
  app.add_option("poses", *inputs, "Pose files (*.pose.csv from aam track) or folders of them")->required();
  app.add_option("-o,--output", *output, "Head-motion file to write (head_motion.json)")->required();
  app.add_option("--fps", *fps, "Frame rate of the tracked clips")->capture_default_str();
  return [inputs, output, fps]() {
    const std::vector<fs::path> files = pose_files(*inputs);
    ensure_not_an_input(*output, files);
    std::vector<std::vector<face::FramePose>> clips;
    for (const fs::path& file : files) clips.push_back(face::read_poses(file));
    const face::HeadMotionModel model = face::HeadMotionModel::learn(clips, FrameRate::parse(*fps));
    model.save(*output);
    summarise("head motion from {} clips ({} frames): sd log scale {:.4f}, rotation {:.4f} rad, dx {:.4f}, dy {:.4f}",
              model.clips, model.frames, model.components[0].stationary_sd(), model.components[1].stationary_sd(),
              model.components[2].stationary_sd(), model.components[3].stationary_sd());
  };
}

const bool registered = register_command("aam head-motion", setup);

}  // namespace
}  // namespace lipmotion::cli
