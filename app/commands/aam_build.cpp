// lipmotion aam build DIR… -o FACE.aam [--points 23|68] [--params 32]: the AAM from annotated images.
#include "face/aam_build.hpp"
#include "command.hpp"
#include "core/log.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::filesystem::path>>();
  auto output = std::make_shared<std::filesystem::path>();
  auto options = std::make_shared<face::AamBuildOptions>();
  app.add_option("dirs", *dirs, "Folders of images with .pts landmarks of the same name (68 or 23 points)")->required();
  app.add_option("-o,--output", *output, "The face model to write (.aam)")->required();
  app.add_option("--points", options->points, "Landmarks the model uses: 23 (the paper's) or 68")
      ->capture_default_str();
  app.add_option("--params", options->params, "Combined model parameters (the track's features)")
      ->capture_default_str();
  app.add_option("--shape-variance", options->shape_variance, "Fraction of shape variance the shape model keeps")
      ->capture_default_str();
  app.add_option("--texture-variance", options->texture_variance,
                 "Fraction of texture variance the texture model keeps")
      ->capture_default_str();
  app.add_option("--max-texture-modes", options->max_texture_modes, "At most this many texture modes")
      ->capture_default_str();
  app.add_option("--max-texture-pixels", options->max_texture_pixels,
                 "Larger faces get a reference frame smaller by a whole factor (faster fitting)")
      ->capture_default_str();
  return [dirs, output, options]() {
    const face::AamBuildReport report = face::build_aam_file(*dirs, *output, *options);
    summarise("{}", report.summary());
  };
}

const bool registered = register_command("aam build", setup);

}  // namespace
}  // namespace lipmotion::cli
