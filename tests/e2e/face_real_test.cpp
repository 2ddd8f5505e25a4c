// The face model on a person's own recordings (issue 11): an embedded clip made into 720p video
// at test time (the face about a fifth of the frame), tracked with the shipped model and checked
// against the original's track mapped by the known scale and offset; a 720p clip whose face
// leaves the frame for a while; a 720p clip without a face, tracked and annotated.
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

// The 360x288 clip scaled to 600x480 and centred in 1280x720: a pixel centre x goes to
// kScale * x + (kScale - 1) / 2 + 340.
constexpr double kScale = 480.0 / 288.0, kOffsetX = 340 + (kScale - 1) / 2, kOffsetY = 120 + (kScale - 1) / 2;
const std::string kTo720 = "[0:v]scale=600:480[f];[1:v][f]overlay=";
const std::string kGrey720 = "color=c=gray:s=1280x720:r=25";
const std::string kClip = "bbie9s";

namespace fs = std::filesystem;
using testing::file_contents;
using testing::run_cli;
using testing::sample_video;

std::string shipped_model() { return testing::shipped_model_file("face.aam").string(); }

// Runs ffmpeg on the clip and a grey 1280x720 background with `overlay` placing the face (the
// clip's own 25 fps, so frames correspond one to one).
bool make_720p(const fs::path& out, const std::string& overlay) {
  const std::string command = "ffmpeg -nostdin -v error -i " + sample_video(kClip).string() + " -f lavfi -i " +
                              kGrey720 + " -filter_complex \"" + kTo720 + overlay +
                              ":shortest=1\" -an -c:v libx264 -preset veryfast " + "-pix_fmt yuv420p -y " +
                              out.string();
  return std::system(command.c_str()) == 0;
}

// The frames of a .landmarks.csv: one row of numbers per frame (empty where the face was lost).
std::vector<std::vector<double>> landmark_rows(const fs::path& file) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(file_contents(file));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("frame", 0) == 0) continue;
    std::vector<double> values;
    std::istringstream fields(line);
    std::string field;
    for (int column = 0; std::getline(fields, field, ','); ++column)
      if (column >= 2 && !field.empty()) values.push_back(std::stod(field));
    rows.push_back(values);
  }
  return rows;
}

class FaceRealCli : public testing::TempDirTest {};

TEST_F(FaceRealCli, Tracks720pLikeTheOriginal) {
  const fs::path video = temp("hd.mp4");
  if (!make_720p(video, "x=340:y=120")) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const auto original = run_cli({"aam", "track", sample_video(kClip).string(), "--aam", shipped_model(), "-o",
                                 temp("sd.track.csv").string(), "--landmarks-out", temp("sd.landmarks.csv").string()});
  ASSERT_EQ(original.exit_code, 0) << original.err;
  const auto hd = run_cli({"aam", "track", video.string(), "--aam", shipped_model(), "-o",
                           temp("hd.track.csv").string(), "--landmarks-out", temp("hd.landmarks.csv").string()});
  ASSERT_EQ(hd.exit_code, 0) << hd.err;
  EXPECT_NE(hd.out.find("75 frames tracked, 0 lost"), std::string::npos) << hd.out;

  const auto sd_rows = landmark_rows(temp("sd.landmarks.csv")), hd_rows = landmark_rows(temp("hd.landmarks.csv"));
  ASSERT_EQ(sd_rows.size(), 75u);
  ASSERT_EQ(hd_rows.size(), 75u);
  // Mean point distance, in % of the outer eye-corner distance (points 0 and 3 of the 23).
  double error = 0;
  for (std::size_t f = 0; f < 75; ++f) {
    ASSERT_EQ(sd_rows[f].size(), 46u);
    ASSERT_EQ(hd_rows[f].size(), 46u);
    const auto& sd = sd_rows[f];
    const auto& h = hd_rows[f];
    const double eye = kScale * std::hypot(sd[6] - sd[0], sd[7] - sd[1]);
    double sum = 0;
    for (std::size_t p = 0; p < 23; ++p)
      sum += std::hypot(h[2 * p] - (kScale * sd[2 * p] + kOffsetX), h[2 * p + 1] - (kScale * sd[2 * p + 1] + kOffsetY));
    error += 100 * sum / 23 / eye;
  }
  EXPECT_LT(error / 75, 2.0) << "% of the eye distance, 720p against the original's track";
}

TEST_F(FaceRealCli, FaceLeavingTheFrameIsLostThenFoundAgain) {
  // Frames 30 to 49 have the face beyond the frame's right edge.
  const fs::path video = temp("away.mp4");
  if (!make_720p(video, "x='if(between(t,1.18,1.98),1400,340)':y=120:eval=frame")) GTEST_SKIP() << "no ffmpeg CLI";
  const auto r = run_cli({"aam", "track", video.string(), "--aam", shipped_model(), "-o",
                          temp("away.track.csv").string(), "--landmarks-out", temp("away.landmarks.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("75 frames tracked, 20 lost"), std::string::npos) << r.out;
  EXPECT_NE(file_contents(temp("away.track.csv")).find("# lost_frames=20\n"), std::string::npos);
  const std::string poses = file_contents(temp("away.pose.csv"));
  EXPECT_NE(poses.find("\n29,1.160000,1,"), std::string::npos);
  EXPECT_NE(poses.find("\n30,1.200000,0,"), std::string::npos);
  EXPECT_NE(poses.find("\n49,1.960000,0,"), std::string::npos);
  EXPECT_NE(poses.find("\n50,2.000000,1,"), std::string::npos) << "found again on the face's first frame back";
  const auto rows = landmark_rows(temp("away.landmarks.csv"));
  ASSERT_EQ(rows.size(), 75u);
  for (std::size_t f = 0; f < 75; ++f) EXPECT_EQ(rows[f].empty(), f >= 30 && f < 50) << "frame " << f;
}

TEST_F(FaceRealCli, VideoWithoutAFaceIsReportedNotFatalToAnnotation) {
  const fs::path grey = temp("grey.mp4");
  const std::string command = "ffmpeg -nostdin -v error -f lavfi -i " + kGrey720 +
                              ":d=2 -c:v libx264 -preset veryfast " + "-pix_fmt yuv420p -y " + grey.string();
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const auto tracked =
      run_cli({"aam", "track", grey.string(), "--aam", shipped_model(), "-o", temp("grey.track.csv").string()});
  EXPECT_TRUE(testing::is_one_error_line(tracked, "no face found in any frame", 1));
  EXPECT_NE(tracked.err.find("grey.mp4"), std::string::npos) << tracked.err;
  EXPECT_FALSE(fs::exists(temp("grey.track.csv")));

  // Annotating a faceless recording with a good one: the good one's frames, and a warning.
  const fs::path hd = temp("hd.mp4");
  ASSERT_TRUE(make_720p(hd, "x=340:y=120"));
  const auto annotated =
      run_cli({"aam", "annotate", grey.string(), hd.string(), "-o", temp("frames").string(), "--frames", "10"});
  ASSERT_EQ(annotated.exit_code, 0) << annotated.err;
  EXPECT_NE(annotated.err.find("no face found in " + grey.string()), std::string::npos) << annotated.err;
  EXPECT_NE(annotated.out.find("2 media files, 125 frames"), std::string::npos) << annotated.out;
  std::size_t pts = 0;
  for (const auto& f : testing::list_files(temp("frames"))) {
    if (f.extension() != ".pts") continue;
    ++pts;
    EXPECT_EQ(f.filename().string().rfind("hd_", 0), 0u) << f;
  }
  EXPECT_EQ(pts, 10u);
}

}  // namespace
}  // namespace lipmotion
