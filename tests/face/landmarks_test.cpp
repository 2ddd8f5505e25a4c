#include <fstream>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "face/landmarks.hpp"
#include "support/test_support.hpp"

namespace lipmotion::face {
namespace {

using testing::TempDirTest;

class LandmarksTest : public TempDirTest {};

void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST_F(LandmarksTest, PtsRoundTrip) {
  Points p(3, 2);
  p << 1.5, 2.25, 100, 200.125, -3, 4;
  write_pts(temp("a.pts"), p);
  const Points back = read_pts(temp("a.pts"));
  EXPECT_LT((back - p).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(LandmarksTest, ReadsIbugFilesWithoutVersionLine) {
  write_text(temp("b.pts"), "n_points:  2\n{\n1 2\n3 4\n}\n");
  const Points p = read_pts(temp("b.pts"));
  ASSERT_EQ(p.rows(), 2);
  EXPECT_DOUBLE_EQ(p(1, 0), 3);
}

TEST_F(LandmarksTest, RejectsMalformedPtsNamingTheFile) {
  const std::vector<std::string> bad = {"", "version: 1\n{\n1 2\n}\n", "n_points: 3\n{\n1 2\n3 4\n}\n",
                                        "n_points: 1\n{\n1 x\n}\n", "n_points: 1\n{\n1 2\n"};
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const auto path = temp("bad" + std::to_string(i) + ".pts");
    write_text(path, bad[i]);
    try {
      read_pts(path);
      FAIL() << "accepted: " << bad[i];
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), path);
    }
  }
  EXPECT_THROW(read_pts(temp("missing.pts")), Error);
}

TEST_F(LandmarksTest, PaperSchemeSelectsContractIndices) {
  Points ibug(68, 2);
  for (int i = 0; i < 68; ++i) ibug.row(i) << i, 1000 + i;
  const Points paper = select_scheme_points(ibug, PointScheme::paper23);
  ASSERT_EQ(paper.rows(), 23);
  const std::vector<int> expected = {36, 39, 42, 45, 48, 50, 51, 52, 54, 56, 57, 58,
                                     62, 66, 4,  5,  6,  7,  8,  9,  10, 11, 12};
  for (int i = 0; i < 23; ++i) EXPECT_EQ(paper(i, 0), expected[i]);
  EXPECT_EQ(select_scheme_points(paper, PointScheme::paper23), paper);
  EXPECT_THROW(select_scheme_points(paper, PointScheme::ibug68), Error);
  EXPECT_THROW(scheme_for_point_count(24), UsageError);
}

TEST_F(LandmarksTest, LandmarksCsvMarksFramesWithoutFace) {
  LandmarkTrack track{FrameRate{25, 1}, {}};
  Points p(2, 2);
  p << 1, 2, 3, 4;
  track.frames = {p, std::nullopt, p};
  write_landmarks_csv(temp("v.landmarks.csv"), track);
  const LandmarkTrack back = read_landmarks_csv(temp("v.landmarks.csv"), FrameRate{});
  ASSERT_EQ(back.frames.size(), 3u);
  EXPECT_TRUE(back.frames[0].has_value());
  EXPECT_FALSE(back.frames[1].has_value());
  EXPECT_NEAR((*back.frames[2])(1, 1), 4, 1e-9);
}

}  // namespace
}  // namespace lipmotion::face
