// The format writers against the examples Rhubarb Lip Sync's README publishes for each format
// (a recording of "Hi"), and the other exports' layouts.
#include <sstream>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "export/exporters.hpp"

namespace lipmotion::exports {
namespace {

// The README's cues for "Hi": X D C B X over 0.47 s.
Animation hi_animation(FrameRate fps) {
  Animation a;
  a.fps = fps;
  a.duration = 47;
  a.sound_file = R"(C:\Users\Daniel\Desktop\av\hi\hi.wav)";
  a.cues = {{0, 5, MouthShape::X},
            {5, 27, MouthShape::D},
            {27, 31, MouthShape::C},
            {31, 43, MouthShape::B},
            {43, 47, MouthShape::X}};
  return a;
}

std::string written(ExportKind kind, const std::string& file, const Animation& a) {
  std::ostringstream out;
  exporter_for(kind, file)->write(a, out);
  return out.str();
}

TEST(RhubarbFormats, TsvMatchesTheReadme) {
  EXPECT_EQ(written(ExportKind::cues, "hi.tsv", hi_animation({25, 1})),
            "0.00\tX\n0.05\tD\n0.27\tC\n0.31\tB\n0.43\tX\n0.47\tX\n");
}

TEST(RhubarbFormats, XmlMatchesTheReadme) {
  EXPECT_EQ(written(ExportKind::cues, "hi.xml", hi_animation({25, 1})),
            "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
            "<rhubarbResult>\n"
            "  <metadata>\n"
            "    <soundFile>C:\\Users\\Daniel\\Desktop\\av\\hi\\hi.wav</soundFile>\n"
            "    <duration>0.47</duration>\n"
            "  </metadata>\n"
            "  <mouthCues>\n"
            "    <mouthCue start=\"0.00\" end=\"0.05\">X</mouthCue>\n"
            "    <mouthCue start=\"0.05\" end=\"0.27\">D</mouthCue>\n"
            "    <mouthCue start=\"0.27\" end=\"0.31\">C</mouthCue>\n"
            "    <mouthCue start=\"0.31\" end=\"0.43\">B</mouthCue>\n"
            "    <mouthCue start=\"0.43\" end=\"0.47\">X</mouthCue>\n"
            "  </mouthCues>\n"
            "</rhubarbResult>\n");
}

TEST(RhubarbFormats, JsonMatchesTheReadme) {
  EXPECT_EQ(written(ExportKind::cues, "hi.json", hi_animation({25, 1})),
            "{\n"
            "  \"metadata\": {\n"
            "    \"soundFile\": \"C:\\\\Users\\\\Daniel\\\\Desktop\\\\av\\\\hi\\\\hi.wav\",\n"
            "    \"duration\": 0.47\n"
            "  },\n"
            "  \"mouthCues\": [\n"
            "    { \"start\": 0.00, \"end\": 0.05, \"value\": \"X\" },\n"
            "    { \"start\": 0.05, \"end\": 0.27, \"value\": \"D\" },\n"
            "    { \"start\": 0.27, \"end\": 0.31, \"value\": \"C\" },\n"
            "    { \"start\": 0.31, \"end\": 0.43, \"value\": \"B\" },\n"
            "    { \"start\": 0.43, \"end\": 0.47, \"value\": \"X\" }\n"
            "  ]\n"
            "}\n");
}

// Rhubarb's .dat rule at its default 24 fps: frame 1 + floor(24 t), a frame already used is
// skipped, and the closed mouth at the end's frame.
TEST(RhubarbFormats, DatFramesAtTheFrameRate) {
  EXPECT_EQ(written(ExportKind::cues, "hi.dat", hi_animation({24, 1})),
            "MohoSwitch1\n1 X\n2 D\n7 C\n8 B\n11 X\n12 X\n");
}

TEST(RhubarbFormats, BasicShapesOnlyCloseWithA) {
  Animation a = hi_animation({25, 1});
  a.shape_set = ShapeSet::parse("");
  for (MouthCue& cue : a.cues) cue.shape = a.shape_set.nearest(cue.shape);
  EXPECT_EQ(written(ExportKind::cues, "hi.tsv", a), "0.00\tA\n0.05\tD\n0.27\tC\n0.31\tB\n0.43\tA\n0.47\tA\n");
}

TEST(RhubarbFormats, NearestShapesFollowRhubarb) {
  const ShapeSet none = ShapeSet::parse("");
  EXPECT_EQ(none.nearest(MouthShape::G), MouthShape::A);
  EXPECT_EQ(none.nearest(MouthShape::H), MouthShape::C);
  EXPECT_EQ(none.nearest(MouthShape::X), MouthShape::A);
  EXPECT_EQ(ShapeSet::parse("GX").nearest(MouthShape::H), MouthShape::C);
  EXPECT_EQ(ShapeSet::parse("GX").nearest(MouthShape::G), MouthShape::G);
  EXPECT_THROW(ShapeSet::parse("GQ"), UsageError);
}

TEST(RhubarbFormats, NoFramesStillGiveOneCue) {
  Animation a;
  const std::string json = written(ExportKind::cues, "empty.json", a);
  EXPECT_NE(json.find("{ \"start\": 0.00, \"end\": 0.00, \"value\": \"X\" }"), std::string::npos) << json;
  EXPECT_NE(written(ExportKind::cues, "empty.xml", a).find("<soundFile/>"), std::string::npos);
}

TEST(RhubarbFormats, FramesBecomeCentisecondCues) {
  using S = MouthShape;
  const std::vector<S> shapes = {S::X, S::X, S::A, S::D, S::D, S::X};
  // 25 fps: frames are 4 cs; the audio ends inside the last frame.
  const auto cues = cues_of(shapes, {25, 1}, 22);
  ASSERT_EQ(cues.size(), 4u);
  EXPECT_EQ(cues[0].start, 0);
  EXPECT_EQ(cues[0].end, 8);
  EXPECT_EQ(cues[1].shape, S::A);
  EXPECT_EQ(cues[2].start, 12);
  EXPECT_EQ(cues[2].end, 20);
  EXPECT_EQ(cues.back().end, 22);
  // NTSC: frame starts truncated to centiseconds (frame 1 starts at 3.3 cs); a longer sound holds the last shape.
  const auto ntsc = cues_of(shapes, {30000, 1001}, 30);
  EXPECT_EQ(ntsc[1].start, 6);
  EXPECT_EQ(ntsc.back().end, 30);
  // Frames past the sound's end are dropped.
  EXPECT_EQ(cues_of(shapes, {25, 1}, 9).size(), 2u);
}

TEST(ExportFormats, UnknownExtensionsAreUsageErrors) {
  EXPECT_THROW(exporter_for(ExportKind::cues, "a.csv"), UsageError);
  EXPECT_THROW(exporter_for(ExportKind::visemes, "a.tsv"), UsageError);
  EXPECT_THROW(exporter_for(ExportKind::blendshapes, "a"), UsageError);
  EXPECT_NO_THROW(exporter_for(ExportKind::cues, "A.TSV"));
}

Animation two_frames() {
  Animation a;
  a.fps = {30, 1};
  a.visemes.resize(31);
  a.visemes[30][1] = 1.0;
  a.blendshapes.resize(31);
  a.blendshapes[30][blendshape_index("JawOpen")] = 0.5;
  return a;
}

TEST(ExportFormats, LiveLinkFaceLayout) {
  const std::string csv = written(ExportKind::blendshapes, "b.csv", two_frames());
  std::istringstream lines(csv);
  std::string header, first, last, line;
  std::getline(lines, header);
  std::getline(lines, first);
  while (std::getline(lines, line)) last = line;
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 62);
  EXPECT_TRUE(header.starts_with("Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,")) << header;
  EXPECT_NE(header.find(",JawForward,JawRight,JawLeft,JawOpen,MouthClose,MouthFunnel,MouthPucker,"), std::string::npos);
  EXPECT_TRUE(
      header.ends_with(",TongueOut,HeadYaw,HeadPitch,HeadRoll,LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,"
                       "RightEyePitch,RightEyeRoll"));
  EXPECT_TRUE(first.starts_with("00:00:00:00.000,61,0.000000,")) << first;
  // Frame 30 at 30 fps: one second in; JawOpen is the 18th blendshape.
  EXPECT_TRUE(last.starts_with("00:00:01:00.000,61,")) << last;
  std::vector<std::string> fields;
  std::istringstream row(last);
  while (std::getline(row, line, ',')) fields.push_back(line);
  ASSERT_EQ(fields.size(), 63u);
  EXPECT_EQ(fields[2 + blendshape_index("JawOpen")], "0.500000");
}

TEST(ExportFormats, VisemeCsvAndJson) {
  const std::string csv = written(ExportKind::visemes, "v.csv", two_frames());
  EXPECT_TRUE(csv.starts_with("frame,t,sil,PP,FF,TH,DD,kk,CH,SS,nn,RR,aa,E,ih,oh,ou\n0,0.000,0.0000,"))
      << csv.substr(0, 80);
  EXPECT_NE(csv.find("\n30,1.000,0.0000,1.0000,"), std::string::npos);
  const std::string json = written(ExportKind::visemes, "v.json", two_frames());
  EXPECT_NE(json.find("\"names\": [\"sil\", \"PP\", \"FF\""), std::string::npos) << json.substr(0, 200);
  const std::string blend = written(ExportKind::blendshapes, "b.json", two_frames());
  EXPECT_NE(blend.find("\"jawOpen\""), std::string::npos);
  EXPECT_NE(blend.find("\"fps\": \"30\""), std::string::npos);
}

}  // namespace
}  // namespace lipmotion::exports
