// The face model end to end (docs/FACE_MODEL.md): annotate and build on embedded clips, track and render
// an embedded clip with the shipped model and check the rendering against the original, and the
// bad inputs: a video without a face, corrupt and missing models, outputs that would overwrite inputs.
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using testing::list_files;
using testing::run_cli;
using testing::sample_video;
using testing::TempDirTest;

const std::string kClip = "bbie9s";

std::string shipped_model() { return (testing::shipped_model_file("face.aam")).string(); }

// The numbers of the table's "all" row of `aam evaluate`.
std::vector<double> overall_row(const std::string& table) {
  const auto at = table.rfind("\nall ");
  std::istringstream row(table.substr(at + 5));
  std::vector<double> values;
  double v = 0;
  while (row >> v) values.push_back(v);
  return values;
}

class FaceCli : public TempDirTest {};

TEST_F(FaceCli, AnnotatesAndBuildsAModel) {
  const auto annotate = run_cli({"aam", "annotate", sample_video(kClip).string(), sample_video("bbir7s").string(), "-o",
                                 temp("frames").string(), "--frames", "40"});
  ASSERT_EQ(annotate.exit_code, 0) << annotate.err;
  std::size_t pts = 0, png = 0;
  for (const auto& f : list_files(temp("frames"))) {
    pts += f.extension() == ".pts";
    png += f.extension() == ".png";
  }
  EXPECT_EQ(pts, 40u);
  EXPECT_EQ(png, 40u);
  const auto build =
      run_cli({"aam", "build", temp("frames").string(), "-o", temp("small.aam").string(), "--params", "16"});
  ASSERT_EQ(build.exit_code, 0) << build.err;
  EXPECT_NE(build.out.find("combined model 16 parameters"), std::string::npos) << build.out;
  EXPECT_NE(build.out.find("% of the variance"), std::string::npos);
  const auto inspect = run_cli({"aam", "inspect", temp("small.aam").string(), "-o", temp("modes.png").string()});
  ASSERT_EQ(inspect.exit_code, 0) << inspect.err;
  EXPECT_GT(fs::file_size(temp("modes.png")), 1000u);
}

TEST_F(FaceCli, TracksAndRendersAnEmbeddedClip) {
  const std::string track = temp("clip.track.csv").string();
  const auto tracked = run_cli({"aam", "track", sample_video(kClip).string(), "--aam", shipped_model(), "-o", track,
                                "--landmarks-out", temp("clip.landmarks.csv").string()});
  ASSERT_EQ(tracked.exit_code, 0) << tracked.err;
  const std::string text = file_contents(track);
  EXPECT_EQ(text.rfind("# fps=25\n", 0), 0u);
  EXPECT_NE(text.find("frame,t,phone,y0,"), std::string::npos);
  EXPECT_NE(text.find(",y31\n"), std::string::npos);
  EXPECT_EQ(text.find(",y32"), std::string::npos);
  EXPECT_NE(text.find("\n74,2.960000,-,"), std::string::npos);
  EXPECT_TRUE(fs::exists(temp("clip.pose.csv")));
  EXPECT_NE(file_contents(temp("clip.landmarks.csv")).find("frame,t,x0,y0,"), std::string::npos);

  const auto rendered = run_cli({"aam", "render", track, "--aam", shipped_model(), "--background",
                                 sample_video(kClip).string(), "--pose", temp("clip.pose.csv").string(), "--audio",
                                 sample_video(kClip).string(), "-o", temp("clip.mp4").string()});
  ASSERT_EQ(rendered.exit_code, 0) << rendered.err;
  EXPECT_NE(rendered.out.find("75 frames rendered"), std::string::npos);
  EXPECT_GT(fs::file_size(temp("clip.mp4")), 10000u);
  const auto mean_frame = run_cli({"aam", "render", track, "--aam", shipped_model(), "-o", temp("mean.mp4").string()});
  ASSERT_EQ(mean_frame.exit_code, 0) << mean_frame.err;

  // The lower face rendered from the track over the original, against the original.
  const auto evaluated = run_cli({"aam", "evaluate", sample_video(kClip).string(), "--aam", shipped_model()});
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.err;
  const auto all = overall_row(evaluated.out);
  ASSERT_EQ(all.size(), 8u) << evaluated.out;
  EXPECT_EQ(all[1], 0) << "lost frames";
  EXPECT_LT(all[2], 2.0) << "landmark error, % of the eye distance";
  EXPECT_GE(all[5], 28.0) << "lower-face PSNR, dB";
}

TEST_F(FaceCli, VideoWithoutAFaceIsAClearError) {
  const fs::path grey = temp("grey.mp4");
  const std::string command =
      "ffmpeg -v error -f lavfi -i color=c=gray:s=320x240:d=1:r=25 -pix_fmt yuv420p -y " + grey.string();
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const auto r =
      run_cli({"aam", "track", grey.string(), "--aam", shipped_model(), "-o", temp("grey.track.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no face found"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  EXPECT_FALSE(fs::exists(temp("grey.track.csv")));
  EXPECT_FALSE(fs::exists(temp("grey.pose.csv")));
}

TEST_F(FaceCli, FramesWithoutTheFaceAreMarkedLost) {
  // The embedded clip (75 frames), then one second of grey (25 frames).
  const fs::path joined = temp("joined.mp4");
  const std::string command = "ffmpeg -v error -i " + sample_video(kClip).string() +
                              " -f lavfi -i color=c=gray:s=360x288:d=1:r=25 -filter_complex "
                              "\"[0:v][1:v]concat=n=2:v=1:a=0\" -pix_fmt yuv420p -y " +
                              joined.string();
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const auto r = run_cli({"aam", "track", joined.string(), "--aam", shipped_model(), "-o", temp("j.track.csv").string(),
                          "--landmarks-out", temp("j.landmarks.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("100 frames tracked, 25 lost"), std::string::npos) << r.out;
  EXPECT_NE(file_contents(temp("j.track.csv")).find("# lost_frames=25\n"), std::string::npos);
  const std::string poses = file_contents(temp("j.pose.csv"));
  EXPECT_NE(poses.find("\n74,2.960000,1,"), std::string::npos);
  EXPECT_NE(poses.find("\n75,3.000000,0,"), std::string::npos);
  EXPECT_NE(poses.find("\n99,3.960000,0,"), std::string::npos);
  // A lost frame has no landmarks: its coordinates are empty.
  EXPECT_NE(file_contents(temp("j.landmarks.csv")).find("\n99,3.960,,,"), std::string::npos);
}

TEST_F(FaceCli, CorruptOrMissingInputsAreClearErrors) {
  std::ofstream(temp("bad.aam")) << "not a model";
  const auto corrupt = run_cli({"aam", "track", sample_video(kClip).string(), "--aam", temp("bad.aam").string(), "-o",
                                temp("x.track.csv").string()});
  EXPECT_EQ(corrupt.exit_code, 1);
  EXPECT_NE(corrupt.err.find("bad.aam: not a lipmotion face model"), std::string::npos) << corrupt.err;

  const auto no_video = run_cli(
      {"aam", "track", temp("none.mpg").string(), "--aam", shipped_model(), "-o", temp("x.track.csv").string()});
  EXPECT_EQ(no_video.exit_code, 1);
  EXPECT_NE(no_video.err.find("none.mpg"), std::string::npos) << no_video.err;

  const auto no_track = run_cli(
      {"aam", "render", temp("none.track.csv").string(), "--aam", shipped_model(), "-o", temp("x.mp4").string()});
  EXPECT_EQ(no_track.exit_code, 1);
  EXPECT_NE(no_track.err.find("none.track.csv"), std::string::npos) << no_track.err;

  const auto no_images = run_cli({"aam", "build", temp("").string(), "-o", temp("m.aam").string()});
  EXPECT_EQ(no_images.exit_code, 1);
  EXPECT_NE(no_images.err.find(".pts"), std::string::npos) << no_images.err;

  const auto over_input = run_cli(
      {"aam", "track", sample_video(kClip).string(), "--aam", shipped_model(), "-o", sample_video(kClip).string()});
  EXPECT_EQ(over_input.exit_code, 2) << over_input.err;
  EXPECT_TRUE(list_files(temp_dir()).size() == 1u);  // only bad.aam
}

}  // namespace
}  // namespace lipmotion
