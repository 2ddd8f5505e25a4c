// lipmotion labels IN -o OUT [--fps F] [--frames N]: converts alignments between formats, or
// writes their per-frame voted phone labels.
#include "command.hpp"
#include "core/frame_rate.hpp"
#include "track/labels_task.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<track::LabelsOptions>();
  auto fps = std::make_shared<std::string>();
  auto frames = std::make_shared<std::size_t>(0);
  app.add_option("input", options->input, "Alignment: .json, .lab (HTK), .TextGrid (Praat) or .align (GRID)")
      ->required();
  app.add_option("-o,--output", options->output,
                 "Output: .json, .lab or .TextGrid (a conversion), or *.track.csv / *.frames.csv (one voted "
                 "phone per frame, needs --fps)")
      ->required();
  auto* fps_option = app.add_option("--fps", *fps, "Frame rate of the frame labels: 25, 30000/1001, 29.97 …");
  auto* frames_option =
      app.add_option("--frames", *frames, "Number of frames (default: the frames that start within the audio)");
  return [options, fps, frames, fps_option, frames_option]() {
    if (fps_option->count() > 0) options->fps = FrameRate::parse(*fps);
    if (frames_option->count() > 0) options->frames = *frames;
    track::convert_labels(*options);
  };
}

const bool registered = register_command("labels", setup);

}  // namespace
}  // namespace lipmotion::cli
