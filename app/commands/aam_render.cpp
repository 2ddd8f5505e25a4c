// lipmotion aam render TRACK.track.csv --aam FACE.aam [--background VIDEO] [--pose P.pose.csv]
// [--audio MEDIA] -o OUT.mp4: the track's faces drawn and encoded as H.264 with sound.
#include "command.hpp"
#include "core/log.hpp"
#include "face/render.hpp"
#include "max_duration_option.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<face::RenderRequest>();
  app.add_option("track", request->track, "Track of combined parameters (*.track.csv)")->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aam", request->model, SpeakerModel::face, "Face model (.aam)");
  app.add_option("-o,--output", request->output, "Video to write (.mp4, .mkv, .mov)")->required();
  app.add_option("--background", request->background,
                 "Video whose frames to draw on (default: the model's mean frame)");
  app.add_option("--pose", request->pose,
                 "Pose of each frame's face (*.pose.csv from aam track); default: fitted to the background, "
                 "or the mean frame's");
  app.add_option("--audio", request->audio, "Media whose sound to put in the video");
  app.add_option("--crf", request->video.crf, "H.264 quality (x264 CRF, lower is better)")->capture_default_str();
  app.add_option("--preset", request->video.preset, "x264 speed preset")->capture_default_str();
  add_max_duration_option(app, request->max_duration);
  return [request, models]() {
    models->resolve();
    const face::RenderReport report = face::render_to_file(*request);
    summarise("{} frames rendered, faces placed by {}", report.frames, report.pose_source);
  };
}

const bool registered = register_command("aam render", setup);

}  // namespace
}  // namespace lipmotion::cli
