#include "export/exporters.hpp"

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/markup.hpp"
#include "core/text.hpp"

namespace lipmotion::exports {
namespace {

// Rhubarb's times: seconds with two decimals, from whole centiseconds.
std::string seconds(std::int64_t centiseconds) {
  return fmt::format("{}.{:02}", centiseconds / 100, centiseconds % 100);
}

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          out += fmt::format("\\u{:04x}", static_cast<unsigned char>(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

// The cues to write: a sound too short for any frame still gets one (empty) closed-mouth cue, as Rhubarb writes.
std::vector<MouthCue> cues_to_write(const Animation& a) {
  std::vector<MouthCue> cues = a.cues;
  if (cues.empty()) cues.push_back({0, 0, a.shape_set.nearest(MouthShape::X)});
  return cues;
}

class TsvCues final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    for (const MouthCue& cue : a.cues) out << seconds(cue.start) << '\t' << shape_letter(cue.shape) << '\n';
    out << seconds(a.duration) << '\t' << shape_letter(a.shape_set.nearest(MouthShape::X)) << '\n';
  }
};

class JsonCues final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    out << "{\n  \"metadata\": {\n    \"soundFile\": " << json_string(a.sound_file)
        << ",\n    \"duration\": " << seconds(a.duration) << "\n  },\n  \"mouthCues\": [\n";
    const std::vector<MouthCue> cues = cues_to_write(a);
    for (std::size_t i = 0; i < cues.size(); ++i)
      out << (i > 0 ? ",\n" : "") << "    { \"start\": " << seconds(cues[i].start)
          << ", \"end\": " << seconds(cues[i].end) << ", \"value\": \"" << shape_letter(cues[i].shape) << "\" }";
    out << "\n  ]\n}\n";
  }
};

class XmlCues final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    out << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<rhubarbResult>\n  <metadata>\n";
    if (a.sound_file.empty())
      out << "    <soundFile/>\n";
    else
      out << "    <soundFile>" << escape_markup(a.sound_file) << "</soundFile>\n";
    out << "    <duration>" << seconds(a.duration) << "</duration>\n  </metadata>\n  <mouthCues>\n";
    for (const MouthCue& cue : cues_to_write(a))
      out << "    <mouthCue start=\"" << seconds(cue.start) << "\" end=\"" << seconds(cue.end) << "\">"
          << shape_letter(cue.shape) << "</mouthCue>\n";
    out << "  </mouthCues>\n</rhubarbResult>\n";
  }
};

// Moho's switch data: a header line, then "FRAME SHAPE" wherever the shape changes, frames
// counted from 1 at the animation's rate, and the closed mouth at the end.
class DatCues final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    const auto frame_of = [&](std::int64_t centiseconds) { return 1 + centiseconds * a.fps.num / (100 * a.fps.den); };
    out << "MohoSwitch1\n";
    std::int64_t last = 0;
    for (const MouthCue& cue : a.cues) {
      const std::int64_t frame = frame_of(cue.start);
      if (frame == last) continue;
      out << frame << ' ' << shape_letter(cue.shape) << '\n';
      last = frame;
    }
    std::int64_t end = frame_of(a.duration);
    if (end == last) ++end;
    out << end << ' ' << shape_letter(a.shape_set.nearest(MouthShape::X)) << '\n';
  }
};

template <std::size_t N>
void write_csv_rows(const Animation& a, const std::vector<std::array<double, N>>& rows, std::ostream& out) {
  for (std::size_t f = 0; f < rows.size(); ++f) {
    out << f << fmt::format(",{:.3f}", a.fps.frame_time(static_cast<std::int64_t>(f)));
    for (const double w : rows[f]) out << fmt::format(",{:.4f}", w);
    out << '\n';
  }
}

template <std::size_t N>
void write_json_frames(const Animation& a, std::string_view format, const std::array<std::string_view, N>& names,
                       bool camel_case, const std::vector<std::array<double, N>>& rows, std::ostream& out) {
  out << "{\n  \"format\": \"" << format << "\",\n  \"version\": 1,\n  \"fps\": " << json_string(a.fps.to_string())
      << ",\n  \"names\": [";
  for (std::size_t i = 0; i < N; ++i) {
    std::string name(names[i]);
    if (camel_case) name[0] = static_cast<char>(name[0] - 'A' + 'a');
    out << (i > 0 ? ", " : "") << json_string(name);
  }
  out << "],\n  \"frames\": [";
  for (std::size_t f = 0; f < rows.size(); ++f) {
    out << (f > 0 ? ",\n" : "\n")
        << fmt::format("    {{ \"t\": {:.3f}, \"weights\": [", a.fps.frame_time(std::int64_t(f)));
    for (std::size_t i = 0; i < N; ++i) out << (i > 0 ? ", " : "") << fmt::format("{:.4f}", rows[f][i]);
    out << "] }";
  }
  out << "\n  ]\n}\n";
}

class CsvVisemes final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    out << "frame,t";
    for (const std::string_view name : kVisemeNames) out << ',' << name;
    out << '\n';
    write_csv_rows(a, a.visemes, out);
  }
};

class JsonVisemes final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    write_json_frames(a, "lipmotion-visemes", kVisemeNames, false, a.visemes, out);
  }
};

// Live Link Face's recording: a non-drop-frame timecode (HH:MM:SS:FF.mmm, frames counted at the
// whole rate nearest the animation's), the count of values after it (52 blendshapes and 9
// rotations), the blendshapes, and the head's and eyes' rotations (0: the face model has none).
class LiveLinkFaceBlendshapes final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    static constexpr std::string_view kRotations[] = {"HeadYaw",     "HeadPitch",     "HeadRoll",
                                                      "LeftEyeYaw",  "LeftEyePitch",  "LeftEyeRoll",
                                                      "RightEyeYaw", "RightEyePitch", "RightEyeRoll"};
    out << "Timecode,BlendShapeCount";
    for (const std::string_view name : kBlendshapeNames) out << ',' << name;
    for (const std::string_view name : kRotations) out << ',' << name;
    out << '\n';
    const auto per_second = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(a.fps.value())));
    const std::size_t count = kBlendshapeNames.size() + std::size(kRotations);
    for (std::size_t f = 0; f < a.blendshapes.size(); ++f) {
      const auto frame = static_cast<std::int64_t>(f);
      const std::int64_t second = frame / per_second;
      out << fmt::format("{:02}:{:02}:{:02}:{:02}.000,{}", second / 3600, second / 60 % 60, second % 60,
                         frame % per_second, count);
      for (const double w : a.blendshapes[f]) out << fmt::format(",{:.6f}", w);
      for (std::size_t i = 0; i < std::size(kRotations); ++i) out << ",0";
      out << '\n';
    }
  }
};

class JsonBlendshapes final : public Exporter {
 public:
  void write(const Animation& a, std::ostream& out) const override {
    write_json_frames(a, "lipmotion-blendshapes", kBlendshapeNames, true, a.blendshapes, out);
  }
};

}  // namespace

std::string_view kind_option(ExportKind kind) {
  switch (kind) {
    case ExportKind::cues:
      return "--cues";
    case ExportKind::visemes:
      return "--visemes";
    case ExportKind::blendshapes:
      return "--blendshapes";
  }
  return "";
}

std::unique_ptr<Exporter> exporter_for(ExportKind kind, const std::filesystem::path& file) {
  const std::string extension = to_lower(file.extension().string());
  switch (kind) {
    case ExportKind::cues:
      if (extension == ".tsv") return std::make_unique<TsvCues>();
      if (extension == ".json") return std::make_unique<JsonCues>();
      if (extension == ".xml") return std::make_unique<XmlCues>();
      if (extension == ".dat") return std::make_unique<DatCues>();
      throw UsageError("--cues: unknown format (expected .tsv, .json, .xml or .dat, Rhubarb Lip Sync's)", file);
    case ExportKind::visemes:
      if (extension == ".csv") return std::make_unique<CsvVisemes>();
      if (extension == ".json") return std::make_unique<JsonVisemes>();
      throw UsageError("--visemes: unknown format (expected .csv or .json)", file);
    case ExportKind::blendshapes:
      if (extension == ".csv") return std::make_unique<LiveLinkFaceBlendshapes>();
      if (extension == ".json") return std::make_unique<JsonBlendshapes>();
      throw UsageError("--blendshapes: unknown format (expected .csv, Live Link Face's, or .json)", file);
  }
  throw UsageError("unknown export", file);
}

}  // namespace lipmotion::exports
