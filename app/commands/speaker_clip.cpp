// lipmotion speaker clip JOBS_DIR ID: one line of a plan's jobs.txt: the clip's per-clip passes
// (align, track, and a training clip's eyes for the blinks) into the plan's work folder.
#include <memory>
#include <string>

#include "command.hpp"
#include "speaker/build.hpp"
#include "speaker_options.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto jobs_dir = std::make_shared<std::filesystem::path>();
  auto id = std::make_shared<std::string>();
  auto jobs = std::make_shared<unsigned>(1);
  app.add_option("jobs_dir", *jobs_dir, "The plan's folder (lipmotion speaker plan -o)")->required();
  app.add_option("id", *id, "The clip's ID (its media file's name without extension)")->required();
  add_jobs_option(app, *jobs)->capture_default_str();
  return [=]() {
    set_jobs(*jobs);
    speaker::build_clip(*jobs_dir, *id);
  };
}

const bool registered = register_command("speaker clip", setup);

}  // namespace
}  // namespace lipmotion::cli
