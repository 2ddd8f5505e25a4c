// lipmotion speaker build MEDIA_OR_DIR… [--transcripts DIR] -o SPEAKER_DIR: from a person's
// recordings to a speaker that animates (their aligner, face model and dynamics models, a report
// card), resuming from its work cache when run again.
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "core/log.hpp"
#include "speaker/build.hpp"
#include "speaker_options.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<speaker::SpeakerBuildOptions>();
  auto binding = std::make_shared<BuildOptionBinding>();
  auto jobs = std::make_shared<unsigned>(0);
  auto plan = std::make_shared<std::filesystem::path>();
  app.footer(
      "Each media file is a clip (ID.mp4 …, folders searched recursively) with its transcript ID.txt (plain words)\n"
      "or a timed alignment (ID.align .json .TextGrid) beside it or in --transcripts DIR; a long recording with\n"
      "subtitles beside it (ID.srt, ID.vtt) is cut at their cues into clips ID_001 …. The build trains the\n"
      "speaker's aligner on the training clips, aligns every clip, annotates a sample of frames with dlib, builds\n"
      "the face model, tracks every clip, trains the dynamics models on the training clips whose face was never\n"
      "lost, learns the speaker's blinks from the training clips' eyes (dlib on every frame), and measures the\n"
      "dynamics on the held-out clips. SPEAKER_DIR gets speaker.json, the models, report/ (the\n"
      "report card, a figure and preview.mp4) and work/, the cache: run the same command again after a kill, or\n"
      "with more clips, and only unfinished or new work is done. A clip that cannot be used is reported, not fatal.\n"
      "Examples:\n"
      "  lipmotion speaker build ~/videos/me -o me/               # ID.mp4 beside ID.txt\n"
      "  lipmotion speaker build clips/ --transcripts words/ --models dpds,slds -o me/\n"
      "  lipmotion animate --speaker me/ --text \"Hello there.\" -o hello.mp4");
  auto* media = app.add_option("media", options->inputs, "The person's recordings: media files or folders of them");
  auto* from = app.add_option("--from", *plan, "Finish a plan (lipmotion speaker plan) whose per-clip jobs have run");
  app.add_option("-o,--output", options->output, "The speaker folder to write")->required();
  add_build_options(app, *options, *binding);
  add_jobs_option(app, *jobs);
  for (CLI::Option* option : binding->options) option->excludes(from);
  media->excludes(from);
  return [=]() {
    set_jobs(*jobs);
    if (from->count() > 0) {
      const std::filesystem::path output = options->output;
      *options = speaker::read_plan_options(*plan);
      options->output = output;
    } else {
      if (options->inputs.empty()) throw UsageError("no recordings given (media files or folders), nor --from a plan");
      complete_build_options(*options, *binding);
    }
    const speaker::SpeakerBuildReport report = speaker::build_speaker(*options);
    summarise("{}", report.summary());
  };
}

const bool registered = register_command("speaker build", setup);

}  // namespace
}  // namespace lipmotion::cli
