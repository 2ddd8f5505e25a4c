// The face model (.aam) and the head motion beside it (head_motion.json).
#include "fuzz/fuzz_support.hpp"

#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "face/aam_model.hpp"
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

}  // namespace lipmotion::fuzz
