// The face model (.aam) and the head motion and blinks beside it (head_motion.json, blinks.json).
#include "fuzz/fuzz_support.hpp"

#include <cmath>
#include <optional>
#include <vector>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "face/aam_model.hpp"
#include "face/blink_model.hpp"
#include "face/head_motion.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

void fuzz_face_model(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(with_checksum(input), ".aam");
  face::AamModel model;
  bool loaded = false;
  parse_or_clean_error(file, [&] {
    model = face::AamModel::load(file);
    loaded = true;
  });
  if (!loaded) return;
  // Draw the faces two standard deviations either side of the mean, as rendering would.
  for (const double side : {-2.0, 2.0}) {
    const Eigen::VectorXd combined = side * model.combined_variances.cwiseSqrt();
    std::vector<float> texture(static_cast<std::size_t>(model.texture_size()));
    model.texture_of(combined, texture.data());
    for (float& value : texture) value = float(model.mean_gain * value + model.mean_bias);
    const face::Points points = model.image_points(model.shape_params_of(combined), model.mean_frame_pose);
    face::RgbImage target = model.mean_frame;
    face::PiecewiseAffineWarp::DrawBuffer buffer;
    model.warp().draw(texture.data(), points, target, buffer);
  }
}

void fuzz_head_motion(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".json");
  std::optional<face::HeadMotionModel> model;
  parse_or_clean_error(file, [&] { model = face::HeadMotionModel::load(file); });
  if (!model) return;
  // A minute of motion at another rate than the model's, as an animation would draw it: poses a
  // drawing can use (finite).
  for (const face::HeadOffset& offset : model->sample(1500, FrameRate{30000, 1001}, 7)) {
    const face::Similarity pose = offset.applied_to(face::Similarity{});
    if (!std::isfinite(pose.a) || !std::isfinite(pose.b) || !std::isfinite(pose.tx) || !std::isfinite(pose.ty))
      throw Violation("a head motion that loads samples a pose that is not finite");
  }
  const fs::path saved = scratch_folder() / "saved_head_motion.json";
  model->save(saved);
  try {
    face::HeadMotionModel::load(saved);
  } catch (const std::exception& e) {
    throw Violation("a head motion that loads and saves does not load again: " + shorten(describe(e)));
  }
}

void fuzz_blinks(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".json");
  std::optional<face::BlinkModel> model;
  parse_or_clean_error(file, [&] { model = face::BlinkModel::load(file); });
  if (!model) return;
  // A minute of blinks at another rate than the model's, each closure drawn as an animation would
  // (into a small frame: the patch is clipped to it): closures in [0, 1].
  std::vector<double> closures(1800);
  model->sample_closure(FrameRate{30, 1}, 7, closures);
  face::RgbImage frame(64, 48, 128);
  for (double closure : closures) {
    if (!(closure >= 0 && closure <= 1)) throw Violation("a blinks file that loads samples a closure outside [0, 1]");
    face::draw_blink(*model, closure, face::Similarity{1, 0, -double(model->x0), -double(model->y0)}, frame);
  }
  const fs::path saved = scratch_folder() / "saved_blinks.json";
  model->save(saved);
  try {
    face::BlinkModel::load(saved);
  } catch (const std::exception& e) {
    throw Violation("a blinks file that loads and saves does not load again: " + shorten(describe(e)));
  }
}

}  // namespace lipmotion::fuzz
