// Recordings as users bring them, through the CLI: a phone's MP3 or AAC and a browser's VP9/Opus
// WebM of the embedded clip align like the clip itself, a phone video stored upside down with its
// rotation tag is tracked like the upright clip, and a cut recording is one error line naming it.
// The recordings are made by the ffmpeg CLI (skipped without it).
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;
using testing::sample_video;

constexpr const char* kClip = "bbie9s";
constexpr const char* kText = "bin blue in e nine soon";

class RealMediaCli : public testing::TempDirTest {
 protected:
  // `input` (the embedded clip by default) converted by the ffmpeg CLI with `options` into the
  // temporary `file`; empty when ffmpeg failed.
  fs::path recording(const std::string& file, const std::string& options,
                     const fs::path& input = sample_video(kClip)) const {
    const fs::path path = temp(file);
    const std::string command =
        "ffmpeg -nostdin -loglevel error -y -i '" + input.string() + "' " + options + " '" + path.string() + "'";
    if (std::system(command.c_str()) != 0) return {};
    return path;
  }

  nlohmann::json aligned_words(const fs::path& media) const {
    const fs::path out = temp(media.filename().string() + ".json");
    const auto r = run_cli({"align", media.string(), "--text", kText, "-o", out.string()});
    EXPECT_EQ(r.exit_code, 0) << media << ": " << r.err;
    // The words, each with its start and end.
    return nlohmann::json::parse(std::ifstream(out)).at("words");
  }
};

TEST_F(RealMediaCli, PhoneAndBrowserRecordingsAlignLikeTheOriginal) {
  const nlohmann::json original = aligned_words(sample_video(kClip));
  ASSERT_EQ(original.size(), 6u);
  for (const auto& [file, options] : std::vector<std::pair<std::string, std::string>>{
           {"phone.mp3", "-vn -c:a libmp3lame -b:a 128k"},
           {"phone.m4a", "-vn -c:a aac -ar 48000"},
           {"browser.webm", "-c:v libvpx-vp9 -deadline realtime -cpu-used 8 -b:v 200k -c:a libopus"}}) {
    const fs::path media = recording(file, options);
    if (media.empty()) GTEST_SKIP() << "the ffmpeg CLI cannot make " << file;
    const nlohmann::json words = aligned_words(media);
    ASSERT_EQ(words.size(), original.size()) << file;
    // Lossy coding moves a boundary by a frame (10 ms) or two at most.
    for (std::size_t w = 0; w < original.size(); ++w) {
      EXPECT_EQ(words[w].at("word"), original[w].at("word")) << file;
      for (const char* end : {"start", "end"}) {
        EXPECT_NEAR(words[w].at(end).get<double>(), original[w].at(end).get<double>(), 0.021) << file << " " << end;
      }
    }
  }
}

// The face parameters (y0 ...) of each frame of a track file.
std::vector<std::vector<double>> track_rows(const fs::path& track) {
  std::istringstream in(testing::file_contents(track));
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("frame,", 0) == 0) continue;
    std::istringstream fields(line);
    std::vector<double> row;
    std::string field;
    for (int column = 0; std::getline(fields, field, ','); ++column) {
      if (column >= 3) row.push_back(std::stod(field));  // after frame, t and phone
    }
    rows.push_back(row);
  }
  return rows;
}

TEST_F(RealMediaCli, RotatedPhoneVideoIsTrackedLikeTheUprightClip) {
  // Stored upside down, losslessly, with the tag that turns it back (written by a stream copy: the
  // ffmpeg CLI drops it when encoding): the tracker must see the same upright face, frame for frame.
  const fs::path upright = recording("upright.mp4", "-an -t 1 -c:v libx264 -qp 0");
  const fs::path stored = recording("stored.mp4", "-an -t 1 -vf hflip,vflip -c:v libx264 -qp 0");
  if (upright.empty() || stored.empty()) GTEST_SKIP() << "the ffmpeg CLI cannot make H.264";
  const fs::path phone = recording("phone.mp4", "-c copy -metadata:s:v:0 rotate=180", stored);
  ASSERT_FALSE(phone.empty());
  const fs::path aam = testing::shipped_model_file("face.aam");
  for (const fs::path& video : {phone, upright}) {
    const fs::path track = temp(video.stem().string() + ".csv");
    const auto r = run_cli({"aam", "track", video.string(), "--aam", aam.string(), "-o", track.string()});
    ASSERT_EQ(r.exit_code, 0) << video << ": " << r.err;
  }
  const auto rotated_rows = track_rows(temp("phone.csv"));
  const auto upright_rows = track_rows(temp("upright.csv"));
  ASSERT_EQ(rotated_rows.size(), 25u);
  ASSERT_EQ(rotated_rows.size(), upright_rows.size());
  double difference = 0, size = 0;
  for (std::size_t f = 0; f < upright_rows.size(); ++f) {
    ASSERT_EQ(rotated_rows[f].size(), upright_rows[f].size());
    for (std::size_t p = 0; p < upright_rows[f].size(); ++p) {
      difference += std::abs(rotated_rows[f][p] - upright_rows[f][p]);
      size += std::abs(upright_rows[f][p]);
    }
  }
  // The same pictures; at most the chroma's siting, interpolated the other way up, tells them apart.
  EXPECT_LT(difference, 0.01 * size);
}

TEST_F(RealMediaCli, ACutRecordingIsOneErrorLineNamingIt) {
  const fs::path whole = recording("phone.mp3", "-vn -c:a libmp3lame");
  if (whole.empty()) GTEST_SKIP() << "the ffmpeg CLI cannot make MP3";
  const std::string bytes = testing::file_contents(whole);
  const fs::path cut = temp("cut.mp3");
  testing::write_file(cut, bytes.substr(0, bytes.size() * 6 / 10));
  const auto r = run_cli({"mfcc", cut.string(), "-o", temp("cut.csv").string()});
  EXPECT_TRUE(testing::is_one_error_line(r, cut.string() + ": truncated audio", 1));
  EXPECT_FALSE(fs::exists(temp("cut.csv")));
}

}  // namespace
}  // namespace lipmotion
