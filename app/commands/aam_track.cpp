// lipmotion aam track VIDEO --aam FACE.aam -o OUT.track.csv [--landmarks-out OUT.landmarks.csv]
// [--alignment A.json]: the AAM's combined parameters for every frame, and each frame's pose in
// OUT.pose.csv beside the track.
#include "command.hpp"
#include "core/log.hpp"
#include "export_options.hpp"
#include "face/tracker.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<face::TrackFilesRequest>();
  app.add_option("video", request->video, "Video to track")->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aam", request->model, SpeakerModel::face, "Face model (.aam)");
  app.add_option("-o,--output", request->output, "Track to write (*.track.csv); the poses go to *.pose.csv beside it")
      ->required();
  app.add_option("--landmarks-out", request->landmarks_output,
                 "Also write the model's landmarks per frame (*.landmarks.csv)");
  app.add_option("--alignment", request->alignment, "Alignment (.json, .lab, .TextGrid) whose phones label the frames");
  app.add_option("--iterations", request->options.fit.max_iterations, "Fit iterations per frame at most")
      ->capture_default_str();
  app.add_option("--refine-iterations", request->options.fit.refine_iterations,
                 "Refinement steps on the combined parameters per frame at most")
      ->capture_default_str();
  app.add_option("--lost-residual", request->options.lost_residual,
                 "Unexplained texture (RMS, normalised units) beyond which the face counts as lost")
      ->capture_default_str();
  app.add_option("--predictor", request->options.predictor, "dlib's 68-point shape predictor")->capture_default_str();
  app.add_option("--detect-size", request->options.detect_size,
                 "Longer side, in pixels, of the frames dlib's face detector sees (larger frames are shrunk for it)")
      ->capture_default_str();
  auto exports = std::make_shared<exports::ExportRequest>();
  add_export_options(app, *exports, nullptr, /*landmarks=*/false);
  return [request, models, exports]() {
    models->resolve();
    // The speaker's calibration when the face model has one, else this video's own frames.
    exports::ExportSession exported(*exports, request->model, models->speaker(),
                                    {request->video, request->output, request->landmarks_output},
                                    exports::MissingCalibration::use_clip);
    const face::FaceTrack result = face::track_to_files(*request);
    exported.write_tracked(result.track, result.poses, request->video);
    summarise("{} frames tracked, {} lost, dlib run {} times", result.track.frames(), result.lost_frames,
              result.detections);
  };
}

const bool registered = register_command("aam track", setup);

}  // namespace
}  // namespace lipmotion::cli
