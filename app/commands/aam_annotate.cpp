// lipmotion aam annotate MEDIA… -o DIR [--frames N]: dlib's 68 landmarks on a sample of frames that
// covers the variety of mouth shapes, as frame PNGs and .pts files for `aam build`.
#include "command.hpp"
#include "core/log.hpp"
#include "face/annotate.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto media = std::make_shared<std::vector<std::filesystem::path>>();
  auto output = std::make_shared<std::filesystem::path>();
  auto options = std::make_shared<face::AnnotateOptions>();
  app.add_option("media", *media, "Video files, or folders searched for them")->required();
  app.add_option("-o,--output", *output, "Folder for the frame images and their .pts landmarks")->required();
  app.add_option("--frames", options->frames, "Frames to select in all")->capture_default_str();
  app.add_option("--detect-every", options->detect_every,
                 "Run dlib's face detector every N frames; between, the face box follows the landmarks")
      ->capture_default_str();
  app.add_option(
         "--sample-every", options->sample_every,
         "Annotate every Nth frame as a candidate; 0: the largest step leaving 8 candidates per frame to select")
      ->capture_default_str();
  app.add_option("--detect-size", options->detect_size,
                 "Longer side, in pixels, of the frames dlib's detector sees (larger frames are scaled down for it)")
      ->capture_default_str();
  app.add_option("--predictor", options->predictor, "dlib's 68-point shape predictor")->capture_default_str();
  return [media, output, options]() {
    const face::AnnotateReport report = face::annotate_media(*media, *output, *options);
    summarise("{}", report.summary());
    for (const auto& path : report.media_without_face) warn("no face found in {}", path.string());
  };
}

const bool registered = register_command("aam annotate", setup);

}  // namespace
}  // namespace lipmotion::cli
