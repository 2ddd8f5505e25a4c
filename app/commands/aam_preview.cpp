// lipmotion aam preview VIDEO --aam FACE.aam -o sheet.png: frames of a tracked video beside the
// model's reconstruction and the fitted landmarks.
#include "command.hpp"
#include "face/inspect.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<face::PreviewRequest>();
  app.add_option("video", request->video, "Video to track")->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aam", request->model, SpeakerModel::face, "Face model (.aam)");
  app.add_option("-o,--output", request->output, "Picture to write (.png): frame, reconstruction, landmarks per row")
      ->required();
  app.add_option("--frames", request->frames, "Frames to show, spread over the video")->capture_default_str();
  return [request, models]() {
    models->resolve();
    face::write_preview_sheet(*request);
  };
}

const bool registered = register_command("aam preview", setup);

}  // namespace
}  // namespace lipmotion::cli
