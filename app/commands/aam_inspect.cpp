// lipmotion aam inspect FACE.aam -o modes.png: the mean face and the leading modes at ±3 s.d.
#include "command.hpp"
#include "face/inspect.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<face::InspectRequest>();
  auto models = ModelOptions::add_to(app);
  models->add(app, "model", request->model, SpeakerModel::face, "Face model (.aam)");
  app.add_option("-o,--output", request->output, "Picture to write (.png): a row per mode at -3, 0, +3 s.d.")
      ->required();
  app.add_option("--modes", request->modes, "Leading combined modes to show")->capture_default_str();
  return [request, models]() {
    models->resolve();
    face::write_mode_sheet(*request);
  };
}

const bool registered = register_command("aam inspect", setup);

}  // namespace
}  // namespace lipmotion::cli
