#include "track/track_io.hpp"

#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion::track {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

Track random_track(std::size_t frames, Eigen::Index dim, FrameRate fps, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 3.0);
  Track track;
  track.fps = fps;
  track.metadata = {{"source", "s1/bbaf2n.mpg"}, {"aam", "face.aam"}};
  track.features.resize(static_cast<Eigen::Index>(frames), dim);
  for (std::size_t i = 0; i < frames; ++i) {
    track.phones.push_back(i % 5 == 4 ? phonetics::kNoPhone
                                      : static_cast<phonetics::PhoneId>(rng() % phonetics::kPhoneCount));
    for (Eigen::Index k = 0; k < dim; ++k)
      track.features(static_cast<Eigen::Index>(i), k) = normal(rng) * std::pow(10.0, k % 7 - 3);
  }
  return track;
}

void expect_same_track(const Track& a, const Track& b) {
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.fps.num, b.fps.num);
  EXPECT_EQ(a.phones, b.phones);
  EXPECT_EQ(a.metadata, b.metadata);
  ASSERT_EQ(a.features.rows(), b.features.rows());
  ASSERT_EQ(a.features.cols(), b.features.cols());
  EXPECT_TRUE(a.features == b.features) << "features differ";
}

class TrackIoTest : public testing::TempDirTest {
 protected:
  fs::path write(const std::string& content, const std::string& name = "t.track.csv") {
    write_text_atomically(temp(name), content);
    return temp(name);
  }
  void expect_error(const std::string& content, const std::string& part) {
    const fs::path file = write(content);
    try {
      read_track(file);
      ADD_FAILURE() << "no error for:\n" << content;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ": "));
      EXPECT_THAT(e.what(), HasSubstr(part));
    }
  }
};

TEST_F(TrackIoTest, RoundTripIsLossless) {
  for (const FrameRate fps : {FrameRate{25, 1}, FrameRate{30000, 1001}, FrameRate{100, 1}}) {
    const Track a = random_track(500, 32, fps, 7);
    write_track(temp("a.track.csv"), a);
    expect_same_track(read_track(temp("a.track.csv")), a);
  }
}

TEST_F(TrackIoTest, TracksWithoutFeaturesRoundTrip) {
  const Track a = random_track(10, 0, {25, 1}, 3);
  write_track(temp("labels.track.csv"), a);
  EXPECT_THAT(read_file(temp("labels.track.csv")), HasSubstr("frame,t,phone\n0,0.000000,"));
  expect_same_track(read_track(temp("labels.track.csv")), a);
}

TEST_F(TrackIoTest, WritesTheContractsForm) {
  Track track;
  track.fps = {30000, 1001};
  track.phones = {phonetics::kSilence, phonetics::parse_phone("AA"), phonetics::kNoPhone};
  track.features.resize(3, 2);
  track.features << 0.1234, -2, 1e-300, 5.5, 3, 0;
  write_track(temp("x.track.csv"), track);
  EXPECT_EQ(read_file(temp("x.track.csv")),
            "# fps=30000/1001\nframe,t,phone,y0,y1\n0,0.000000,SIL,0.1234,-2\n1,0.033367,AA,1e-300,5.5\n"
            "2,0.066733,-,3,0\n");
}

TEST_F(TrackIoTest, StreamingWriterWritesTheSameAsWriteTrack) {
  const Track a = random_track(20, 4, {25, 1}, 11);
  write_track(temp("a.track.csv"), a);
  std::ostringstream out;
  TrackWriter writer(out, a.fps, a.dim(), a.metadata);
  for (std::size_t i = 0; i < a.frames(); ++i)
    writer.write(i, a.phones[i], a.features.row(static_cast<Eigen::Index>(i)).data());
  EXPECT_EQ(writer.frames_written(), 20u);
  EXPECT_EQ(out.str(), read_file(temp("a.track.csv")));
}

TEST_F(TrackIoTest, StreamingWriterRefusesDisorderAndNonFiniteValues) {
  std::ostringstream out;
  TrackWriter writer(out, {25, 1}, 2);
  const double good[2] = {1, 2};
  const double bad[2] = {1, std::nan("")};
  EXPECT_THROW(writer.write(1, phonetics::kSilence, good), Error);
  writer.write(0, phonetics::kSilence, good);
  EXPECT_THROW(writer.write(1, phonetics::kSilence, bad), Error);
  EXPECT_THROW(TrackWriter(out, {25, 1}, 0, {{"a=b", "c"}}), Error);
}

TEST_F(TrackIoTest, WriteTrackLeavesNothingOnError) {
  Track track = random_track(5, 3, {25, 1}, 1);
  track.features(4, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(write_track(temp("bad.track.csv"), track), Error);
  track.features(4, 2) = 0.0;
  track.phones.pop_back();
  EXPECT_THROW(write_track(temp("bad.track.csv"), track), Error);
  EXPECT_TRUE(testing::list_files(temp_dir()).empty());
}

TEST_F(TrackIoTest, FrameRateFromTheFileOrTheCaller) {
  const fs::path no_fps = write("frame,t,phone,y0\n0,0.000,SIL,1\n1,0.040,B,2\n");
  EXPECT_EQ(read_track(no_fps, FrameRate{25, 1}).fps, (FrameRate{25, 1}));
  EXPECT_THROW(read_track(no_fps), Error);
  const fs::path with_fps = write("# fps=25\nframe,t,phone,y0\n0,0,SIL,1\n", "w.track.csv");
  EXPECT_EQ(read_track(with_fps, FrameRate{25, 1}).frames(), 1u);
  EXPECT_THROW(read_track(with_fps, FrameRate{30, 1}), Error);
}

TEST_F(TrackIoTest, AcceptsThreeDecimalTimesAndCrLf) {
  const Track track =
      read_track(write("# fps=30000/1001\r\nframe,t,phone,y0\r\n0,0.000,SIL,1\r\n1,0.033,sil,2\r\n2,0.067,aa1,3\r\n"));
  EXPECT_EQ(track.frames(), 3u);
  EXPECT_EQ(track.phones[2], phonetics::parse_phone("AA"));
  EXPECT_EQ(track.features(2, 0), 3.0);
}

TEST_F(TrackIoTest, StrictErrorsNameFileAndLine) {
  const std::string head = "# fps=25\nframe,t,phone,y0,y1\n";
  expect_error("frame,t,phone,y0\n0,0,SIL,1\n", "no frame rate");
  expect_error("# fps=abc\nframe,t,phone\n0,0,SIL\n", "line 1: invalid frame rate 'abc'");
  expect_error("# fps=0\nframe,t,phone\n0,0,SIL\n", "line 1: invalid frame rate '0'");
  expect_error("# fps=25\n# fps=30\nframe,t,phone\n0,0,SIL\n", "line 2: a second '# fps=' line");
  expect_error("# just a comment\nframe,t,phone\n", "line 1: expected a '# key=value' line");
  expect_error("# fps=25\nframe,time,phone\n0,0,SIL\n", "line 2: expected the header");
  expect_error("# fps=25\nframe,t,phone,y1\n0,0,SIL,1\n", "line 2: expected the header");
  expect_error("# fps=25\n", "no header line");
  expect_error(head, "no frames");
  expect_error(head + "0,0,SIL,1,2\n2,0.08,SIL,1,2\n", "line 4: frame 2 where frame 1 was expected");
  expect_error(head + "1,0.04,SIL,1,2\n", "line 3: frame 1 where frame 0 was expected");
  expect_error(head + "x,0,SIL,1,2\n", "line 3: frame 'x' is not a frame number");
  expect_error(head + "0,0,SIL,1,2\n1,0.05,SIL,1,2\n", "line 4: t = 0.05 but frame 1");
  expect_error(head + "0,0,QQ,1,2\n", "line 3: unknown phone label 'QQ'");
  expect_error(head + "0,0,SIL,1\n", "line 3: too few columns");
  expect_error(head + "0,0,SIL,1,2,3\n", "line 3: too many columns");
  expect_error(head + "0,0,SIL,1,nan\n", "line 3: y1 is nan");
  expect_error(head + "0,0,SIL,inf,1\n", "line 3: y0 is inf");
  expect_error(head + "0,0,SIL,1,2x\n", "line 3: y1 '2x' is not a number");
  expect_error(head + "0,0,SIL,1,\n", "line 3: y1 '' is not a number");
  expect_error(head + "0,0,SIL,1,2\n# late=1\n", "line 4: '# key=value' lines must come before the header");
  expect_error(head + "0,0,SIL,1,2\n1,0.04", "line 4: too few columns (no phone)");
  expect_error("", "empty file");
  expect_error("# fps=25\nframe,t,phone\n0,0,\xFE\n", "line 3: not UTF-8");
}

TEST_F(TrackIoTest, ReadTracksExpandsFoldersInNameOrder) {
  fs::create_directories(temp("corpus"));
  for (const std::string name : {"b", "a", "c"}) {
    Track t = random_track(3 + name[0] - 'a', 2, {25, 1}, static_cast<unsigned>(name[0]));
    write_track(temp("corpus/" + name + ".track.csv"), t);
  }
  write_text_atomically(temp("corpus/notes.txt"), "not a track");
  write_track(temp("single.track.csv"), random_track(9, 2, {25, 1}, 5));
  const auto tracks = read_tracks({temp("corpus"), temp("single.track.csv")});
  ASSERT_EQ(tracks.size(), 4u);
  EXPECT_EQ(tracks[0].frames(), 3u);  // a
  EXPECT_EQ(tracks[1].frames(), 4u);  // b
  EXPECT_EQ(tracks[2].frames(), 5u);  // c
  EXPECT_EQ(tracks[3].frames(), 9u);
  fs::create_directories(temp("empty"));
  EXPECT_THROW(read_tracks({temp("empty")}), Error);
  EXPECT_THROW(read_tracks({temp("corpus"), temp("missing.track.csv")}), Error);
}

}  // namespace
}  // namespace lipmotion::track
