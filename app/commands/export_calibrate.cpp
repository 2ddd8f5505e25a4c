// lipmotion export calibrate TRACKS… --aam FACE.aam [-o FACE.mouth.json]: the speaker's mouth
// calibration for the exports, from their tracked frames (docs/EXPORTS.md).
#include "command.hpp"
#include "core/log.hpp"
#include "export/calibrate.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<exports::CalibrateRequest>();
  app.add_option("tracks", request->tracks, "The speaker's tracks (*.track.csv, or folders of them) from aam track")
      ->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aam", request->face_model, SpeakerModel::face, "Face model the tracks were made with");
  app.add_option("-o,--output", request->output,
                 "Calibration to write (default: FACE.mouth.json beside the face model)");
  return [request, models]() {
    models->resolve();
    const exports::MouthCalibration c = exports::calibrate_to_file(*request);
    summarise("mouth calibrated on {} frames of {} tracks", c.frames, c.tracks);
  };
}

const bool registered = register_command("export calibrate", setup);

}  // namespace
}  // namespace lipmotion::cli
