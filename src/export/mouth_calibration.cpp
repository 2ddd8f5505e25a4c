#include "export/mouth_calibration.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/phone_classes.hpp"

namespace lipmotion::exports {
namespace {

constexpr std::string_view kFormat = "lipmotion-mouth-calibration";
constexpr int kVersion = kMouthCalibrationVersion;
// Version 1 files have no phones.
constexpr int kOldestVersion = 1;

// The value below which `fraction` of the sorted values lie (linear between neighbours).
double percentile(const std::vector<double>& sorted, double fraction) {
  const double position = fraction * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (position - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

// Without phones, the lips count as closed up to this fraction of the opening's range above its 5th percentile.
constexpr double kUnlabelledClosure = 0.08;

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

// A span that cannot be zero (a measure that never changes would divide by nothing).
double span(double from, double to) { return std::max(to - from, 1e-9); }

void read_phone_openings(const nlohmann::json& json, std::array<PhoneOpening, phonetics::kPhoneCount>& phones,
                         const std::filesystem::path& file) {
  if (!json.is_object()) throw Error("\"phones\" is not an object", file);
  for (const auto& [name, entry] : json.items()) {
    const std::optional<phonetics::PhoneId> phone = phonetics::find_phone(name);
    if (!phone || *phone == phonetics::kNoPhone)
      throw Error(fmt::format("\"phones\": unknown phone '{}'", shorten(name)), file);
    PhoneOpening& p = phones[*phone];
    p = {entry.at("frames").get<std::size_t>(), entry.at("opening").get<double>()};
    if (p.frames == 0 || !std::isfinite(p.opening) || p.opening < 0)
      throw Error(fmt::format("\"phones\": {} has no frames or an opening out of range", name), file);
  }
}

}  // namespace

double MouthCalibration::scaled(std::size_t measure, double value) const {
  const MeasureRange& r = ranges.at(measure);
  return clamp01((value - r.p5) / span(r.p5, r.p95));
}

double MouthCalibration::above_median(std::size_t measure, double value) const {
  const MeasureRange& r = ranges.at(measure);
  return clamp01((value - r.p50) / span(r.p50, r.p95));
}

double MouthCalibration::below_median(std::size_t measure, double value) const {
  const MeasureRange& r = ranges.at(measure);
  return clamp01((r.p50 - value) / span(r.p5, r.p50));
}

void MouthCalibration::save(const std::filesystem::path& file) const {
  nlohmann::ordered_json json;
  json["format"] = kFormat;
  json["version"] = kVersion;
  json["face_model_id"] = face_model_id;
  json["frames"] = frames;
  json["tracks"] = tracks;
  json["closed_opening"] = closed_opening;
  nlohmann::ordered_json measures = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < MouthMeasures::kCount; ++i)
    measures[std::string(MouthMeasures::kNames[i])] = {
        {"p5", ranges[i].p5}, {"p50", ranges[i].p50}, {"p95", ranges[i].p95}};
  json["measures"] = std::move(measures);
  nlohmann::ordered_json phone_openings = nlohmann::ordered_json::object();
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (phones[p].frames > 0)
      phone_openings[std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)))] = {
          {"frames", phones[p].frames}, {"opening", phones[p].opening}};
  json["phones"] = std::move(phone_openings);
  write_text_atomically(file, json.dump(2) + "\n");
}

MouthCalibration MouthCalibration::load(const std::filesystem::path& file) {
  const std::string text = read_file(file);
  MouthCalibration c;
  try {
    const auto json = nlohmann::json::parse(text);
    if (!json.is_object() || json.value("format", "") != kFormat) throw Error("not a mouth calibration", file);
    const int version = json.at("version").get<int>();
    if (version < kOldestVersion || version > kVersion)
      throw Error(fmt::format("mouth calibration version {} (this program reads versions {} to {})",
                              json.at("version").dump(), kOldestVersion, kVersion),
                  file);
    c.face_model_id = json.at("face_model_id").get<std::string>();
    c.frames = json.at("frames").get<std::size_t>();
    c.tracks = json.at("tracks").get<std::size_t>();
    c.closed_opening = json.at("closed_opening").get<double>();
    if (!std::isfinite(c.closed_opening)) throw Error("closed_opening is not a number", file);
    const auto& measures = json.at("measures");
    for (std::size_t i = 0; i < MouthMeasures::kCount; ++i) {
      const auto& m = measures.at(std::string(MouthMeasures::kNames[i]));
      MeasureRange& r = c.ranges[i];
      r = {m.at("p5").get<double>(), m.at("p50").get<double>(), m.at("p95").get<double>()};
      if (!std::isfinite(r.p5) || !std::isfinite(r.p95) || !(r.p5 <= r.p50 && r.p50 <= r.p95))
        throw Error(fmt::format("measure {}: percentiles out of order", MouthMeasures::kNames[i]), file);
    }
    if (version >= 2) read_phone_openings(json.at("phones"), c.phones, file);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("corrupt mouth calibration (") + e.what() + ")", file);
  }
  return c;
}

MouthCalibration calibrate_mouth(const FaceGeometry& geometry, const std::vector<track::Track>& tracks) {
  std::array<std::vector<double>, MouthMeasures::kCount> values;
  std::vector<double> closures;  // each bilabial run's least opening
  std::array<PhoneOpening, phonetics::kPhoneCount> phones{};
  std::size_t frames = 0;
  for (const track::Track& track : tracks) {
    if (track.dim() != geometry.model().parameter_count())
      throw Error(
          fmt::format("a track has {} parameters, the face model {}", track.dim(), geometry.model().parameter_count()));
    for (Eigen::Index f = 0; f < track.features.rows(); ++f) {
      const MouthMeasures m = geometry.measures(track.features.row(f).transpose());
      for (std::size_t i = 0; i < MouthMeasures::kCount; ++i) values[i].push_back(m[i]);
      const auto frame = static_cast<std::size_t>(f);
      if (const phonetics::PhoneId phone = track.phones[frame]; phone != phonetics::kNoPhone) {
        ++phones[phone].frames;
        phones[phone].opening += m.opening;
      }
      if (phonetics::is_bilabial(track.phones[frame])) {
        if (frame == 0 || track.phones[frame - 1] != track.phones[frame]) closures.push_back(m.opening);
        closures.back() = std::min(closures.back(), m.opening);
      }
      ++frames;
    }
  }
  if (frames == 0) throw Error("no tracked frames to calibrate the mouth on");
  MouthCalibration c;
  for (std::size_t i = 0; i < MouthMeasures::kCount; ++i) {
    std::sort(values[i].begin(), values[i].end());
    c.ranges[i] = {percentile(values[i], 0.05), percentile(values[i], 0.5), percentile(values[i], 0.95)};
  }
  const MeasureRange& opening = c.ranges[measure::opening];
  std::sort(closures.begin(), closures.end());
  c.closed_opening =
      closures.empty() ? opening.p5 + kUnlabelledClosure * (opening.p95 - opening.p5) : percentile(closures, 0.75);
  for (PhoneOpening& p : phones)
    if (p.frames > 0) p.opening /= static_cast<double>(p.frames);
  c.phones = phones;
  c.face_model_id = geometry.model().id();
  c.frames = frames;
  c.tracks = tracks.size();
  return c;
}

std::filesystem::path calibration_file_for(const std::filesystem::path& face_model_file) {
  std::filesystem::path file = face_model_file;
  return file.replace_extension(".mouth.json");
}

MouthCalibration load_calibration_for(const face::AamModel& model, const std::filesystem::path& face_model_file) {
  const std::filesystem::path file = calibration_file_for(face_model_file);
  if (!std::filesystem::exists(file))
    throw Error(fmt::format("the face model {} has no mouth calibration: make it from the speaker's tracks with "
                            "`lipmotion export calibrate TRACKS… --aam {}`",
                            face_model_file.string(), face_model_file.string()),
                file);
  MouthCalibration c = MouthCalibration::load(file);
  if (!model.id().empty() && c.face_model_id != model.id())
    throw Error(fmt::format("was made for another face model ({}) than {} ({}): calibrate again", c.face_model_id,
                            face_model_file.string(), model.id()),
                file);
  return c;
}

}  // namespace lipmotion::exports
