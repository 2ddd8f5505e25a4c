// lipmotion aam evaluate VIDEO… --aam FACE.aam [-o report.json]: landmark error, jitter, speed and
// lower-face PSNR of the face model against dlib run on every frame.
#include <iostream>

#include "command.hpp"
#include "face/evaluate.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto request = std::make_shared<face::EvaluateRequest>();
  app.add_option("videos", request->videos, "Held-out videos to track")->required();
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aam", request->model, SpeakerModel::face, "Face model (.aam)");
  app.add_option("-o,--output", request->output, "Also write the figures as JSON");
  app.add_option("--iterations", request->tracking.fit.max_iterations, "Fit iterations per frame at most")
      ->capture_default_str();
  app.add_option("--refine-iterations", request->tracking.fit.refine_iterations,
                 "Refinement steps on the combined parameters per frame at most")
      ->capture_default_str();
  app.add_option("--detect-size", request->tracking.detect_size,
                 "Longer side, in pixels, of the frames dlib's detector sees (larger frames are scaled down for it)")
      ->capture_default_str();
  app.add_option("--predictor", request->tracking.predictor, "dlib's 68-point shape predictor")->capture_default_str();
  return [request, models]() {
    models->resolve();
    std::cout << face::evaluate_face_model(*request).table();
  };
}

const bool registered = register_command("aam evaluate", setup);

}  // namespace
}  // namespace lipmotion::cli
