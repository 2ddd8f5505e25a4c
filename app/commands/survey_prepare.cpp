// lipmotion survey prepare POOL -o survey.json [--methods real,dpds,…] [--seed N]: the forced-choice
// test (paper section 4) from a pool of videos, one per (clip, method).
#include <memory>

#include <fmt/ranges.h>

#include "command.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "survey/pool.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<survey::PrepareOptions>();
  auto methods = std::make_shared<std::string>();
  app.footer(
      "The pool is a folder of CLIP.METHOD.mp4 files (also .webm, .ogv), or a CSV manifest with the header\n"
      "'clip,method,file'. The videos of one clip must share its original sound (scripts/build_survey_pool makes\n"
      "such a pool from the embedded GRID clips). Each participant then judges every ordered pair of methods once\n"
      "(12 pairs for 4 methods), each pair on one clip, in an order drawn from --seed and the participant's number.");
  app.add_option("pool", options->pool, "Folder of CLIP.METHOD.mp4 videos, or a manifest CSV (clip,method,file)")
      ->required();
  app.add_option("-o,--output", options->output, "The test file to write (survey.json), for survey serve")->required();
  app.add_option("--methods", *methods, "Comma-separated methods to test, in report order (default: all; real first)");
  app.add_option("--seed", options->seed, "Seed of the participants' designs")->capture_default_str();
  return [=]() {
    for (const std::string_view name : split(*methods, ','))
      if (!trim(name).empty()) options->methods.emplace_back(trim(name));
    const survey::Survey survey = survey::prepare_survey(*options);
    summarise("{}: {} methods ({}), {} clips, {} videos; {} pairs per participant", options->output.string(),
              survey.methods.size(), fmt::join(survey.methods, ", "), survey.clips.size(), survey.videos.size(),
              survey.pairs_per_participant());
  };
}

const bool registered = register_command("survey prepare", setup);

}  // namespace
}  // namespace lipmotion::cli
