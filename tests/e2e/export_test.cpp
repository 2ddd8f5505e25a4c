// The animator exports on animate, generate, stream and aam track, on the embedded sample with
// the shipped speaker: Rhubarb cues in its four formats (read back by Rhubarb's rules), visemes,
// blendshapes and landmarks, and how bad requests fail.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using testing::run_cli;

struct Cue {
  double start = 0, end = 0;
  char shape = '?';
};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string field; std::getline(in, field, separator);) fields.push_back(field);
  return fields;
}

// Rhubarb's TSV: "START\tSHAPE" per cue, the last line the end with the closed mouth.
std::vector<Cue> read_tsv_cues(const fs::path& file, double* end) {
  std::vector<Cue> cues;
  for (const std::string& line : lines_of(file_contents(file))) {
    const auto fields = split(line, '\t');
    EXPECT_EQ(fields.size(), 2u) << line;
    EXPECT_EQ(fields[1].size(), 1u) << line;
    if (!cues.empty()) cues.back().end = std::stod(fields[0]);
    cues.push_back({std::stod(fields[0]), 0, fields[1][0]});
  }
  *end = cues.back().start;
  cues.pop_back();
  return cues;
}

std::vector<Cue> read_json_cues(const fs::path& file, double* duration) {
  const auto json = nlohmann::json::parse(file_contents(file));
  *duration = json.at("metadata").at("duration").get<double>();
  std::vector<Cue> cues;
  for (const auto& cue : json.at("mouthCues"))
    cues.push_back(
        {cue.at("start").get<double>(), cue.at("end").get<double>(), cue.at("value").get<std::string>().at(0)});
  return cues;
}

// <mouthCue start="S" end="E">V</mouthCue>, one a line.
std::vector<Cue> read_xml_cues(const fs::path& file, double* duration) {
  std::vector<Cue> cues;
  for (const std::string& line : lines_of(file_contents(file))) {
    const auto at = [&](const std::string& key) {
      const std::size_t p = line.find(key) + key.size();
      return std::stod(line.substr(p, line.find('"', p) - p));
    };
    if (line.find("<duration>") != std::string::npos) *duration = std::stod(line.substr(line.find('>') + 1));
    if (line.find("<mouthCue ") == std::string::npos) continue;
    cues.push_back({at("start=\""), at("end=\""), line[line.find("\">") + 2]});
  }
  return cues;
}

// Moho switch data: "MohoSwitch1", then "FRAME SHAPE" lines, 1-based frames increasing.
std::vector<std::pair<long, char>> read_dat(const fs::path& file) {
  const auto lines = lines_of(file_contents(file));
  EXPECT_EQ(lines.at(0), "MohoSwitch1");
  std::vector<std::pair<long, char>> keys;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto fields = split(lines[i], ' ');
    EXPECT_EQ(fields.size(), 2u) << lines[i];
    keys.emplace_back(std::stol(fields[0]), fields[1][0]);
    if (keys.size() > 1) {
      EXPECT_GT(keys.back().first, keys[keys.size() - 2].first);
    }
  }
  EXPECT_EQ(keys.at(0).first, 1);
  return keys;
}

void expect_contiguous(const std::vector<Cue>& cues, double end) {
  ASSERT_FALSE(cues.empty());
  EXPECT_EQ(cues.front().start, 0.0);
  for (std::size_t i = 1; i < cues.size(); ++i) EXPECT_DOUBLE_EQ(cues[i].start, cues[i - 1].end);
  EXPECT_NEAR(cues.back().end, end, 1e-9);
  for (const Cue& cue : cues) EXPECT_NE(std::string("ABCDEFGHX").find(cue.shape), std::string::npos);
}

struct Phone {
  double start, end;
  std::string name;
};
std::vector<Phone> alignment_phones(const fs::path& file) {
  std::vector<Phone> phones;
  const auto json = nlohmann::json::parse(file_contents(file));
  for (const auto& p : json.at("phones"))
    phones.push_back({p.at("start").get<double>(), p.at("end").get<double>(), p.at("phone").get<std::string>()});
  return phones;
}

// The shapes of the cues overlapping [start, end).
std::string shapes_during(const std::vector<Cue>& cues, double start, double end) {
  std::string shapes;
  for (const Cue& cue : cues)
    if (cue.start < end && cue.end > start) shapes += cue.shape;
  return shapes;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = double(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
  return sab / std::sqrt(saa * sbb);
}

// Column `name` of a CSV with a header line (comment lines skipped).
std::vector<double> csv_column(const fs::path& file, const std::string& name) {
  std::vector<double> values;
  int column = -1;
  for (const std::string& line : lines_of(file_contents(file))) {
    if (line.empty() || line[0] == '#') continue;
    const auto fields = split(line, ',');
    if (column < 0) {
      column = int(std::find(fields.begin(), fields.end(), name) - fields.begin());
      EXPECT_LT(column, int(fields.size())) << name << " in " << file;
      continue;
    }
    values.push_back(std::stod(fields.at(std::size_t(column))));
  }
  return values;
}

// Inner-lip opening per frame from a 23-point landmarks CSV (points 12 and 13 are iBUG 62 and 66).
std::vector<double> landmark_opening(const fs::path& file) {
  const auto top = csv_column(file, "y12"), bottom = csv_column(file, "y13");
  std::vector<double> opening;
  for (std::size_t i = 0; i < top.size(); ++i) opening.push_back(bottom[i] - top[i]);
  return opening;
}

// A comma: eSpeak NG pauses there, a silence of several frames inside the speech.
constexpr const char* kSentence = "bin blue, at f two now";

class ExportCommandTest : public testing::TempDirTest {
 protected:
  // animate once with every export; the other commands and formats reuse its alignment.
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("lipmotion_export_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const auto r = run_cli({"animate", "--text", kSentence, "--alignment-out", at("speech.json"), "--audio-out",
                            at("speech.wav"), "--track-out", at("speech.track.csv"), "--cues", at("speech.cues.json"),
                            "--visemes", at("speech.visemes.csv"), "--blendshapes", at("speech.blendshapes.csv"),
                            "--landmarks-out", at("speech.landmarks.csv")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string at(const std::string& name) { return (dir_ / name).string(); }
  static fs::path dir_;
};
fs::path ExportCommandTest::dir_;

TEST_F(ExportCommandTest, AnimateCuesCoverTheSpeechWithClosuresAndSilence) {
  double duration = 0;
  const auto cues = read_json_cues(at("speech.cues.json"), &duration);
  const auto phones = alignment_phones(at("speech.json"));
  const double end = std::floor(phones.back().end * 100 + 1e-6) / 100;
  EXPECT_NEAR(duration, end, 1e-9);
  expect_contiguous(cues, end);
  const auto json = nlohmann::json::parse(file_contents(at("speech.cues.json")));
  EXPECT_EQ(json["metadata"]["soundFile"], fs::absolute(at("speech.wav")).string());
  int bilabials = 0, silences = 0;
  for (const Phone& p : phones) {
    const std::string during = shapes_during(cues, p.start, p.end);
    if (p.name == "B" || p.name == "P" || p.name == "M") {
      ++bilabials;
      EXPECT_NE(during.find('A'), std::string::npos) << p.name << " at " << p.start << ": " << during;
    }
    // A silence that covers most of a frame is that frame's phone (docs/FORMATS.md, "Frame labelling by voting"): X.
    if (p.name == "SIL" && p.end - p.start >= 0.06) {
      ++silences;
      EXPECT_NE(during.find('X'), std::string::npos) << "silence at " << p.start << ": " << during;
    }
  }
  EXPECT_GE(bilabials, 2);  // "bin blue"
  EXPECT_GE(silences, 1);   // the comma's
}

TEST_F(ExportCommandTest, FramesOfEveryExportMatchTheTrack) {
  const std::size_t frames = csv_column(at("speech.track.csv"), "y0").size();
  ASSERT_GT(frames, 25u);
  EXPECT_EQ(csv_column(at("speech.visemes.csv"), "sil").size(), frames);
  EXPECT_EQ(csv_column(at("speech.landmarks.csv"), "x0").size(), frames);
  const auto jaw = csv_column(at("speech.blendshapes.csv"), "JawOpen");
  const auto close = csv_column(at("speech.blendshapes.csv"), "MouthClose");
  ASSERT_EQ(jaw.size(), frames);
  EXPECT_GT(*std::max_element(jaw.begin(), jaw.end()), 0.5);
  EXPECT_GT(*std::max_element(close.begin(), close.end()), 0.9);
  // The visemes of a frame sum to one.
  const auto lines = lines_of(file_contents(at("speech.visemes.csv")));
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto fields = split(lines[i], ',');
    ASSERT_EQ(fields.size(), 17u);
    double total = 0;
    for (std::size_t k = 2; k < fields.size(); ++k) total += std::stod(fields[k]);
    EXPECT_NEAR(total, 1.0, 2e-3) << lines[i];
  }
  // jawOpen follows the face's own inner-lip opening, in the video's pixels.
  EXPECT_GE(correlation(jaw, landmark_opening(at("speech.landmarks.csv"))), 0.8);
}

TEST_F(ExportCommandTest, GenerateWritesTheSameCuesInEveryFormat) {
  double json_end = 0, tsv_end = 0, xml_end = 0;
  const auto reference = read_json_cues(at("speech.cues.json"), &json_end);
  for (const std::string format : {"tsv", "xml", "dat"}) {
    const auto r = run_cli({"generate", "--alignment", at("speech.json"), "--fps", "25", "-o", at("gen.track.csv"),
                            "--cues", at("gen." + format)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const auto tsv = read_tsv_cues(at("gen.tsv"), &tsv_end);
  const auto xml = read_xml_cues(at("gen.xml"), &xml_end);
  EXPECT_EQ(tsv_end, json_end);
  EXPECT_EQ(xml_end, json_end);
  expect_contiguous(tsv, json_end);
  ASSERT_EQ(tsv.size(), reference.size());
  ASSERT_EQ(xml.size(), reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    EXPECT_EQ(tsv[i].shape, reference[i].shape);
    EXPECT_EQ(xml[i].shape, reference[i].shape);
    EXPECT_EQ(xml[i].start, reference[i].start);
  }
  // Moho frames at 25 fps: a cue starting at t is frame 1 + floor(25 t).
  const auto dat = read_dat(at("gen.dat"));
  EXPECT_EQ(dat.back().first, 1 + long(std::floor(json_end * 25 + 1e-9)));
  EXPECT_EQ(dat[1].first, 1 + long(std::floor(reference[1].start * 25 + 1e-9)));
}

TEST_F(ExportCommandTest, BasicShapesOnlyWhenAsked) {
  const auto r = run_cli({"generate", "--alignment", at("speech.json"), "--fps", "25", "-o", at("basic.track.csv"),
                          "--cues", at("basic.tsv"), "--extended-shapes", ""});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  double end = 0;
  const auto cues = read_tsv_cues(at("basic.tsv"), &end);
  for (const Cue& cue : cues) EXPECT_EQ(std::string("GHX").find(cue.shape), std::string::npos) << cue.shape;
  EXPECT_EQ(file_contents(at("basic.tsv")).substr(0, 6), "0.00\tA");
}

TEST_F(ExportCommandTest, StreamWritesExportsAtItsEnd) {
  std::string labels;
  for (const Phone& p : alignment_phones(at("speech.json")))
    labels += std::to_string(p.start) + " " + std::to_string(p.end) + " " + p.name + "\n";
  const auto r = run_cli(
      {"stream", "--fps", "25", "--cues", at("stream.tsv"), "--blendshapes", at("stream.blendshapes.json")}, labels);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  double end = 0;
  const auto cues = read_tsv_cues(at("stream.tsv"), &end);
  expect_contiguous(cues, end);
  const auto json = nlohmann::json::parse(file_contents(at("stream.blendshapes.json")));
  EXPECT_EQ(json["names"][17], "jawOpen");
  EXPECT_EQ(json["frames"].size(), csv_column(at("speech.track.csv"), "y0").size());
}

// A face model with no calibration beside it: aam track calibrates on the video's own frames.
TEST_F(ExportCommandTest, TrackedVideoGivesLandmarksAndCues) {
  fs::copy_file("models/grid_s1/face.aam", at("tracking.aam"), fs::copy_options::overwrite_existing);
  const auto r = run_cli({"aam", "track", testing::sample_video("bbie9s").string(), "--aam", at("tracking.aam"), "-o",
                          at("clip.track.csv"), "--landmarks-out", at("clip.landmarks.csv"), "--cues", at("clip.tsv"),
                          "--blendshapes", at("clip.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::size_t frames = csv_column(at("clip.track.csv"), "y0").size();
  EXPECT_EQ(csv_column(at("clip.landmarks.csv"), "x22").size(), frames);
  double end = 0;
  const auto cues = read_tsv_cues(at("clip.tsv"), &end);
  expect_contiguous(cues, end);
  EXPECT_NEAR(end, std::floor(frames * 4.0 + 1e-6) / 100, 1e-9);
  EXPECT_GE(correlation(csv_column(at("clip.csv"), "JawOpen"), landmark_opening(at("clip.landmarks.csv"))), 0.8);
}

TEST_F(ExportCommandTest, BadRequestsFailWithOneLine) {
  const auto wrong_format = run_cli({"animate", "--text", "hello", "--cues", at("x.csv")});
  EXPECT_TRUE(testing::is_one_error_line(wrong_format, "--cues", 2));
  const auto bad_shapes = run_cli({"animate", "--text", "hello", "--cues", at("x.tsv"), "--extended-shapes", "GQ"});
  EXPECT_TRUE(testing::is_one_error_line(bad_shapes, "extended", 2));
  const auto same_file =
      run_cli({"animate", "--text", "hello", "--cues", at("same.json"), "--visemes", at("same.json")});
  EXPECT_EQ(same_file.exit_code, 2);
  // A face model without a mouth calibration beside it: named, with how to make one.
  fs::copy_file("models/grid_s1/face.aam", at("face.aam"), fs::copy_options::overwrite_existing);
  const auto uncalibrated = run_cli({"generate", "--alignment", at("speech.json"), "--fps", "25", "-o",
                                     at("u.track.csv"), "--aam", at("face.aam"), "--cues", at("u.tsv")});
  EXPECT_TRUE(testing::is_one_error_line(uncalibrated, "export calibrate", 1));
  EXPECT_FALSE(fs::exists(at("u.tsv")));
  EXPECT_FALSE(fs::exists(at("u.track.csv")));
  const auto no_folder = run_cli({"animate", "--text", "hello", "--cues", at("nowhere/x.tsv")});
  EXPECT_NE(no_folder.exit_code, 0);
}

TEST_F(ExportCommandTest, CalibrateWritesBesideTheFaceModel) {
  fs::copy_file("models/grid_s1/face.aam", at("calibrated.aam"), fs::copy_options::overwrite_existing);
  const auto r =
      run_cli({"export", "calibrate", (testing::sample_dir() / "tracks").string(), "--aam", at("calibrated.aam")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(file_contents(at("calibrated.mouth.json")));
  EXPECT_EQ(json["format"], "lipmotion-mouth-calibration");
  EXPECT_EQ(json["tracks"], testing::sample_ids().size());
  // The shipped speaker's calibration was made the same way from its 317 training tracks: the 30
  // embedded (test) tracks give the same percentiles to within a hundredth of the eye-corner distance.
  const auto shipped = nlohmann::json::parse(file_contents("models/grid_s1/face.mouth.json"))["measures"];
  ASSERT_EQ(json["measures"].size(), shipped.size());
  for (const auto& [measure, percentiles] : shipped.items())
    for (const auto& [percentile, value] : percentiles.items())
      EXPECT_NEAR(json["measures"][measure][percentile].get<double>(), value.get<double>(), 0.01)
          << measure << ' ' << percentile;
  const auto empty = run_cli({"export", "calibrate", at("nothing_here"), "--aam", at("calibrated.aam")});
  EXPECT_NE(empty.exit_code, 0);
}

}  // namespace
}  // namespace lipmotion
