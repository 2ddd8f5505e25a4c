// lipmotion speaker plan MEDIA_OR_DIR… [--transcripts DIR] -o JOBS_DIR: a speaker build for a
// scheduler. The joint passes run here (collect, aligner, annotate, face); the per-clip work (align,
// track) becomes JOBS_DIR/jobs.txt, one `lipmotion speaker clip` command per line, for GNU parallel
// or a Slurm job array (scripts/speaker_parallel, scripts/speaker_slurm.sbatch); then
// `lipmotion speaker build --from JOBS_DIR -o SPEAKER_DIR` trains the rest.
#include <filesystem>
#include <memory>
#include <system_error>

#include "command.hpp"
#include "core/log.hpp"
#include "speaker/build.hpp"
#include "speaker_options.hpp"

namespace lipmotion::cli {
namespace {

std::filesystem::path this_program(const char* fallback) {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path(fallback) : exe;
}

Runner setup(CLI::App& app) {
  auto options = std::make_shared<speaker::SpeakerBuildOptions>();
  auto binding = std::make_shared<BuildOptionBinding>();
  auto jobs = std::make_shared<unsigned>(0);
  auto jobs_dir = std::make_shared<std::filesystem::path>();
  app.footer(
      "Examples:\n"
      "  lipmotion speaker plan ~/videos/me -o jobs/\n"
      "  parallel --jobs 8 < jobs/jobs.txt                 # or: scripts/speaker_parallel jobs/\n"
      "  sbatch --array=1-$(wc -l < jobs/jobs.txt) scripts/speaker_slurm.sbatch jobs/\n"
      "  lipmotion speaker build --from jobs/ -o me/");
  app.add_option("media", options->inputs, "The person's recordings: media files or folders of them")->required();
  app.add_option("-o,--output", *jobs_dir, "The jobs folder to write (plan.json, jobs.txt, work/)")->required();
  add_build_options(app, *options, *binding);
  add_jobs_option(app, *jobs);
  return [=]() {
    set_jobs(*jobs);
    complete_build_options(*options, *binding);
    const speaker::SpeakerPlan plan = speaker::plan_speaker(*options, *jobs_dir, this_program("lipmotion"));
    summarise("{} per-clip jobs in {}; when they have run: lipmotion speaker build --from {} -o SPEAKER_DIR",
              plan.clips, plan.jobs.string(), jobs_dir->string());
  };
}

const bool registered = register_command("speaker plan", setup);

}  // namespace
}  // namespace lipmotion::cli
