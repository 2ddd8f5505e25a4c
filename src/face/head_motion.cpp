#include "face/head_motion.hpp"

#include <cmath>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "face/json_document.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;
using Offsets = std::array<double, HeadMotionModel::kComponents>;

Similarity HeadOffset::applied_to(const Similarity& reference) const {
  const double scale = reference.scale();
  return Similarity::from_pose(scale * std::exp(log_scale), reference.rotation() + rotation, reference.tx + scale * dx,
                               reference.ty + scale * dy);
}

double HeadMotionModel::Component::stationary_sd() const {
  const double denominator = (1 + a2) * ((1 - a2) * (1 - a2) - a1 * a1);
  return innovation_sd * std::sqrt((1 - a2) / denominator);
}

const std::array<std::string, HeadMotionModel::kComponents>& HeadMotionModel::component_names() {
  static const std::array<std::string, kComponents> names{"log_scale", "rotation", "dx", "dy"};
  return names;
}

namespace {

bool stationary(double a1, double a2) { return std::abs(a2) < 1 && a1 + a2 < 1 && a2 - a1 < 1; }

// A head moves by a fraction of its own size: a process this spread out (near the edge of
// stationarity) would scale the face by e or more, turn it by a radian, or move it off the frame.
constexpr double kMaxStationarySd = 1.0;

bool small_enough(const HeadMotionModel::Component& c) { return c.stationary_sd() <= kMaxStationarySd; }

// Each found frame's offset from its clip's mean pose; runs of found frames are kept apart.
std::vector<std::vector<Offsets>> runs_of_offsets(const std::vector<FramePose>& clip) {
  Offsets mean{};
  std::size_t found = 0;
  for (const FramePose& p : clip) {
    if (!p.found) continue;
    const Offsets v{std::log(p.pose.scale()), p.pose.rotation(), p.pose.tx, p.pose.ty};
    for (int c = 0; c < HeadMotionModel::kComponents; ++c) mean[c] += v[c];
    ++found;
  }
  std::vector<std::vector<Offsets>> runs;
  if (found == 0) return runs;
  for (double& m : mean) m /= double(found);
  const double mean_scale = std::exp(mean[0]);
  runs.emplace_back();
  for (const FramePose& p : clip) {
    if (!p.found) {
      if (!runs.back().empty()) runs.emplace_back();
      continue;
    }
    runs.back().push_back({std::log(p.pose.scale()) - mean[0], p.pose.rotation() - mean[1],
                           (p.pose.tx - mean[2]) / mean_scale, (p.pose.ty - mean[3]) / mean_scale});
  }
  return runs;
}

HeadMotionModel::Component fit_ar2(const std::vector<std::vector<Offsets>>& runs, int c) {
  double s11 = 0, s12 = 0, s22 = 0, s01 = 0, s02 = 0, s00 = 0, n = 0;
  for (const auto& run : runs)
    for (std::size_t t = 2; t < run.size(); ++t) {
      const double x0 = run[t][c], x1 = run[t - 1][c], x2 = run[t - 2][c];
      s11 += x1 * x1, s12 += x1 * x2, s22 += x2 * x2, s01 += x0 * x1, s02 += x0 * x2, s00 += x0 * x0, n += 1;
    }
  HeadMotionModel::Component component;
  const double det = s11 * s22 - s12 * s12;
  if (det > 1e-12 * std::max(1e-300, s11 * s22)) {
    component.a1 = (s01 * s22 - s02 * s12) / det;
    component.a2 = (s02 * s11 - s01 * s12) / det;
  }
  // Residual sum of squares of the least-squares fit, floored: a motionless component stays still.
  const double residual = s00 - component.a1 * s01 - component.a2 * s02;
  component.innovation_sd = std::sqrt(std::max(residual / n, 1e-16));
  return component;
}

HeadMotionModel::Component component_from_json(const nlohmann::json& j, const std::string& name, const fs::path& path) {
  if (!j.is_object() || j.value("name", std::string()) != name || !j.contains("ar") || !j["ar"].is_array() ||
      j["ar"].size() != 2 || !j["ar"][0].is_number() || !j["ar"][1].is_number() || !j.contains("innovation_sd") ||
      !j["innovation_sd"].is_number())
    throw Error(
        fmt::format("component {} must be {{\"name\": \"{}\", \"ar\": [a1, a2], \"innovation_sd\": …}}", name, name),
        path);
  HeadMotionModel::Component c{j["ar"][0].get<double>(), j["ar"][1].get<double>(), j["innovation_sd"].get<double>()};
  if (!std::isfinite(c.a1) || !std::isfinite(c.a2) || !stationary(c.a1, c.a2))
    throw Error(fmt::format("component {}: ar [{}, {}] is not a stationary process", name, c.a1, c.a2), path);
  if (!std::isfinite(c.innovation_sd) || c.innovation_sd < 0 || c.innovation_sd > 1)
    throw Error(fmt::format("component {}: innovation_sd must be in [0, 1], not {}", name, c.innovation_sd), path);
  if (!small_enough(c))
    throw Error(
        fmt::format("component {}: its stationary spread {:.3g} is beyond {} (a head moving by more than its size)",
                    name, c.stationary_sd(), kMaxStationarySd),
        path);
  return c;
}

}  // namespace

HeadMotionModel HeadMotionModel::learn(const std::vector<std::vector<FramePose>>& clips, FrameRate fps) {
  std::vector<std::vector<Offsets>> runs;
  HeadMotionModel model;
  model.fps = fps;
  for (const auto& clip : clips) {
    auto clip_runs = runs_of_offsets(clip);
    bool used = false;
    for (auto& run : clip_runs)
      if (run.size() >= 3) {
        model.frames += run.size();
        runs.push_back(std::move(run));
        used = true;
      }
    model.clips += used ? 1 : 0;
  }
  if (model.frames < kMinimumFrames)
    throw Error(fmt::format("head motion needs at least {} tracked frames in runs of three or more; the poses have {}",
                            kMinimumFrames, model.frames));
  for (int c = 0; c < kComponents; ++c) {
    model.components[c] = fit_ar2(runs, c);
    if (!stationary(model.components[c].a1, model.components[c].a2) || !small_enough(model.components[c]))
      throw Error(fmt::format(
          "the {} of the tracked heads does not fit a small stationary motion (ar {} {}, innovation {})",
          component_names()[c], model.components[c].a1, model.components[c].a2, model.components[c].innovation_sd));
  }
  return model;
}

std::vector<HeadOffset> HeadMotionModel::sample(std::size_t count, FrameRate rate, std::uint64_t seed) const {
  // Frames at the model's own rate covering the output, after a burn-in that forgets the start.
  constexpr int kBurnIn = 200;
  const double step = fps.value() / rate.value();  // model frames per output frame
  const std::size_t native = std::size_t(std::ceil(double(count) * step)) + 2;
  std::mt19937_64 random(seed);
  std::normal_distribution<double> normal;
  // Time-major draws: a longer sample starts with the same path.
  std::vector<Offsets> path(native);
  Offsets previous{}, before{};
  for (std::size_t t = 0; t < native + kBurnIn; ++t) {
    Offsets x;
    for (int c = 0; c < kComponents; ++c) {
      const Component& k = components[c];
      x[c] = k.a1 * previous[c] + k.a2 * before[c] + k.innovation_sd * normal(random);
    }
    before = previous, previous = x;
    if (t >= std::size_t(kBurnIn)) path[t - kBurnIn] = x;
  }
  std::vector<HeadOffset> offsets(count);
  for (std::size_t f = 0; f < count; ++f) {
    const double u = double(f) * step;
    const std::size_t i = std::min(std::size_t(u), native - 2);
    const double w = u - double(i);
    auto at = [&](int c) { return (1 - w) * path[i][c] + w * path[i + 1][c]; };
    offsets[f] = {at(0), at(1), at(2), at(3)};
  }
  return offsets;
}

void HeadMotionModel::save(const fs::path& path) const {
  nlohmann::json components_json = nlohmann::json::array();
  for (int c = 0; c < kComponents; ++c)
    components_json.push_back({{"name", component_names()[c]},
                               {"ar", {components[c].a1, components[c].a2}},
                               {"innovation_sd", components[c].innovation_sd},
                               {"sd", components[c].stationary_sd()}});
  const nlohmann::json j{{"format", "lipmotion-head-motion"},
                         {"version", kVersion},
                         {"fps", fps.to_string()},
                         {"clips", clips},
                         {"frames", frames},
                         {"components", components_json}};
  write_text_atomically(path, j.dump(2) + "\n");
}

HeadMotionModel HeadMotionModel::load(const fs::path& path) {
  nlohmann::json j = read_json_document(path, "lipmotion-head-motion", "head-motion", kVersion);
  if (!j.contains("fps") || !j["fps"].is_string()) throw Error("head-motion file without its \"fps\"", path);
  HeadMotionModel model;
  try {
    model.fps = FrameRate::parse(j["fps"].get<std::string>());
  } catch (const std::exception& e) {
    throw Error(std::string("bad \"fps\": ") + e.what(), path);
  }
  if (model.fps.value() <= 0 || model.fps.value() > 1000) throw Error("\"fps\" must be in (0, 1000]", path);
  const auto& list = j.contains("components") ? j["components"] : nlohmann::json();
  if (!list.is_array() || list.size() != kComponents)
    throw Error(fmt::format("\"components\" must list the {} components", kComponents), path);
  for (int c = 0; c < kComponents; ++c) model.components[c] = component_from_json(list[c], component_names()[c], path);
  for (const auto& [key, count] : {std::pair{"clips", &model.clips}, std::pair{"frames", &model.frames}})
    if (j.contains(key)) {
      if (!j[key].is_number_unsigned()) throw Error(fmt::format("\"{}\" must be a count", key), path);
      *count = j[key].get<std::size_t>();
    }
  return model;
}

void move_image(const ImageView& source, const Similarity& motion, RgbImage& target) {
  if (target.width != source.width || target.height != source.height) target = RgbImage(source.width, source.height);
  const Similarity back = motion.inverse();
  for (int y = 0; y < target.height; ++y)
    for (int x = 0; x < target.width; ++x) {
      const Eigen::Vector2d from = back.apply(Eigen::Vector2d(x, y));
      float rgb[3];
      sample_bilinear(source, float(from.x()), float(from.y()), rgb);
      std::uint8_t* out = target.at(x, y);
      for (int c = 0; c < 3; ++c) out[c] = to_byte(rgb[c]);
    }
}

fs::path head_motion_path_for(const fs::path& face_model) { return face_model.parent_path() / "head_motion.json"; }

}  // namespace lipmotion::face
