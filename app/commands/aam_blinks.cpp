// lipmotion aam blinks CLIPS… --aam face.aam -o blinks.json: the blinks of a speaker's clips
// (videos, or folders of them), for animate to blink as the speaker did.
#include <memory>
#include <vector>

#include "command.hpp"
#include "core/atomic_file.hpp"
#include "core/log.hpp"
#include "face/annotate.hpp"
#include "face/blink_model.hpp"

namespace lipmotion::cli {
namespace {

namespace fs = std::filesystem;

Runner setup(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<fs::path>>();
  auto aam = std::make_shared<fs::path>();
  auto output = std::make_shared<fs::path>();
  auto detect_every = std::make_shared<int>(face::kDefaultEyesDetectEvery);
  app.footer(
      "Finds the blinks in the clips (dips of dlib's eye aspect ratio, docs/FACE_MODEL.md \"Blinks\") and learns "
      "their\n"
      "rate, intervals, duration and closure, and the closed eyes' look in the face model's mean frame. Put it beside\n"
      "the speaker's face model as blinks.json: animate then blinks (--no-blinks keeps the eyes open). Give it\n"
      "training clips only. Each clip's frame rate is the one its media declares. (speaker build learns blinks\n"
      "itself.)");
  app.add_option("clips", *inputs, "Videos of the speaker, or folders of them")->required();
  app.add_option("--aam", *aam, "The speaker's face model (the blinks are drawn in its mean frame)")->required();
  app.add_option("-o,--output", *output, "Blinks file to write (blinks.json)")->required();
  app.add_option("--detect-every", *detect_every, "Run dlib's face detector every this many frames")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  return [inputs, aam, output, detect_every]() {
    const std::vector<fs::path> clips = face::expand_media_paths(*inputs);
    std::vector<fs::path> all_inputs = clips;
    all_inputs.push_back(*aam);
    ensure_not_an_input(*output, all_inputs);
    const face::AamModel model = face::AamModel::load(*aam);
    const face::BlinkModel blinks = face::learn_blinks(clips, model, *aam, *detect_every);
    blinks.save(*output);
    summarise(
        "{} blinks in {} clips ({} frames): {:.1f} a minute (gamma intervals, shape {:.2f}), {:.0f} ± {:.0f} ms at "
        "half closure",
        blinks.blinks, blinks.clips, blinks.frames, blinks.rate_per_minute, blinks.interval_shape,
        1e3 * blinks.duration_mean, 1e3 * blinks.duration_sd);
  };
}

const bool registered = register_command("aam blinks", setup);

}  // namespace
}  // namespace lipmotion::cli
