#include "speaker/eye_cache.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
using Json = nlohmann::json;
namespace {

constexpr std::string_view kFormat = "lipmotion-eyes";
constexpr int kVersion = 1;
constexpr int kPoints = 68;
// Far beyond any clip (a day at 60 fps): a corrupt file allocates nothing absurd.
constexpr std::size_t kMaxFrames = 24UL * 3600 * 60;

Json frame_json(const face::EyeFrame& frame, const std::string& image) {
  Json points = Json::array();
  for (int p = 0; p < kPoints; ++p) points.push_back(frame.points(p, 0)), points.push_back(frame.points(p, 1));
  return Json{{"frame", frame.index}, {"x", frame.x0}, {"y", frame.y0}, {"points", points}, {"image", image}};
}

face::EyeFrame frame_of(const Json& j, std::size_t frames, const fs::path& file) {
  const auto fail = [&](const std::string& what) { return Error("not an eye cache file: " + what, file); };
  if (!j.is_object()) throw fail("a frame is not an object");
  face::EyeFrame frame;
  const Json &index = j.value("frame", Json()), &x = j.value("x", Json()), &y = j.value("y", Json());
  if (!index.is_number_unsigned() || index.get<std::size_t>() >= frames) throw fail("frame index out of range");
  if (!x.is_number_unsigned() || !y.is_number_unsigned() || x.get<std::size_t>() > 1u << 16 ||
      y.get<std::size_t>() > 1u << 16)
    throw fail("crop origin out of range");
  frame.index = index.get<std::size_t>();
  frame.x0 = x.get<int>(), frame.y0 = y.get<int>();
  const Json& points = j.value("points", Json());
  if (!points.is_array() || points.size() != 2 * kPoints) throw fail(fmt::format("a frame needs {} points", kPoints));
  frame.points.resize(kPoints, 2);
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!points[k].is_number() || !std::isfinite(points[k].get<double>())) throw fail("a point is not a number");
    frame.points(Eigen::Index(k / 2), Eigen::Index(k % 2)) = points[k].get<double>();
  }
  const Json& image = j.value("image", Json());
  const std::string name = image.is_string() ? image.get<std::string>() : std::string();
  if (name.empty() || fs::path(name).filename() != fs::path(name)) throw fail("a frame's image is not a file name");
  frame.pixels = face::read_image(file.parent_path() / name);
  if (frame.pixels.width < 2 || frame.pixels.height < 2) throw fail("a frame's image is smaller than 2x2");
  return frame;
}

}  // namespace

void write_eyes(const fs::path& file, const face::ClipEyes& eyes) {
  Json ratios = Json::array();
  for (const double r : eyes.ratios) ratios.push_back(std::isfinite(r) ? Json(r) : Json());
  Json pairs = Json::array();
  const std::string stem = file.filename().string().substr(0, file.filename().string().rfind(".json"));
  for (std::size_t k = 0; k < eyes.closed_and_open.size(); ++k) {
    const auto& [closed, open] = eyes.closed_and_open[k];
    const std::string closed_image = fmt::format("{}.{}.closed.png", stem, k);
    const std::string open_image = fmt::format("{}.{}.open.png", stem, k);
    face::write_png(file.parent_path() / closed_image, closed.pixels.view());
    face::write_png(file.parent_path() / open_image, open.pixels.view());
    pairs.push_back(Json{{"closed", frame_json(closed, closed_image)}, {"open", frame_json(open, open_image)}});
  }
  const Json j{{"format", kFormat},
               {"version", kVersion},
               {"fps", eyes.fps.to_string()},
               {"ratios", ratios},
               {"closed_and_open", pairs}};
  write_text_atomically(file, j.dump() + "\n");
}

face::ClipEyes read_eyes(const fs::path& file) {
  const auto fail = [&](const std::string& what) { return Error("not an eye cache file: " + what, file); };
  Json j;
  try {
    j = Json::parse(read_file(file));
  } catch (const nlohmann::json::exception&) {
    throw fail("invalid JSON");
  }
  if (!j.is_object() || j.value("format", Json()) != kFormat || j.value("version", Json()) != kVersion)
    throw fail(fmt::format("expected format \"{}\" version {}", kFormat, kVersion));
  face::ClipEyes eyes;
  const Json& fps = j.value("fps", Json());
  try {
    eyes.fps = FrameRate::parse(fps.is_string() ? fps.get<std::string>() : std::string());
  } catch (const std::exception& e) {
    throw fail(std::string("bad \"fps\": ") + e.what());
  }
  if (!(eyes.fps.value() > 0 && eyes.fps.value() <= 1000)) throw fail("\"fps\" must be in (0, 1000]");
  const Json& ratios = j.value("ratios", Json());
  if (!ratios.is_array() || ratios.size() > kMaxFrames) throw fail("\"ratios\" must list the frames' ratios");
  for (const Json& r : ratios) {
    if (!r.is_null() && !(r.is_number() && std::isfinite(r.get<double>()) && r.get<double>() >= 0))
      throw fail("a ratio is neither a number nor null");
    eyes.ratios.push_back(r.is_null() ? std::numeric_limits<double>::quiet_NaN() : r.get<double>());
  }
  const Json& pairs = j.value("closed_and_open", Json());
  if (!pairs.is_array() || pairs.size() > eyes.ratios.size()) throw fail("\"closed_and_open\" must list frame pairs");
  for (const Json& pair : pairs) {
    if (!pair.is_object() || !pair.contains("closed") || !pair.contains("open")) throw fail("a pair lacks a frame");
    eyes.closed_and_open.emplace_back(frame_of(pair["closed"], eyes.ratios.size(), file),
                                      frame_of(pair["open"], eyes.ratios.size(), file));
  }
  eyes.blinks = face::detect_blinks(eyes.ratios, eyes.fps);
  return eyes;
}

}  // namespace lipmotion::speaker
