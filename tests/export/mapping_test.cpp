// The geometry, calibration and mappings on the speaker's own tracked frames: the embedded GRID
// sample's tracks, calibrated on half the clips and checked on the other half.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "export/mouth_mapping.hpp"
#include "support/test_support.hpp"
#include "track/track_io.hpp"

namespace lipmotion::exports {
namespace {

using lipmotion::testing::sample_dir;
using lipmotion::testing::shipped_model_file;

struct Sample {
  face::AamModel model;
  std::vector<track::Track> calibration_tracks, held_out_tracks;
};

const Sample& sample() {
  static const Sample s = [] {
    Sample s{face::AamModel::load(shipped_model_file("face.aam")), {}, {}};
    const std::vector<track::Track> tracks = track::read_tracks({sample_dir() / "tracks"});
    for (std::size_t i = 0; i < tracks.size(); ++i)
      (i % 2 == 0 ? s.calibration_tracks : s.held_out_tracks).push_back(tracks[i]);
    return s;
  }();
  return s;
}

const MouthCalibration& calibration() {
  static const MouthCalibration c = calibrate_mouth(FaceGeometry(sample().model), sample().calibration_tracks);
  return c;
}

// Held-out frames of these phones: every frame of their runs, or (`extreme`) each run's most
// closed frame (`most_open` false: a closure's moment) or most open one (a vowel's peak).
enum class Pick { all, most_closed, most_open };
std::vector<MouthFrame> phone_frames(std::initializer_list<std::string_view> phones, Pick pick) {
  const FaceGeometry geometry(sample().model);
  std::vector<MouthFrame> frames;
  for (const track::Track& track : sample().held_out_tracks) {
    for (std::size_t begin = 0; begin < track.frames();) {
      std::size_t end = begin;
      while (end < track.frames() && track.phones[end] == track.phones[begin]) ++end;
      if (std::find(phones.begin(), phones.end(), phonetics::phone_name(track.phones[begin])) != phones.end()) {
        std::vector<MouthFrame> run;
        for (std::size_t f = begin; f < end; ++f)
          run.push_back(
              {track.phones[f], geometry.measures(track.features.row(static_cast<Eigen::Index>(f)).transpose())});
        const auto by_opening = [](const MouthFrame& x, const MouthFrame& y) {
          return x.measures.opening < y.measures.opening;
        };
        if (pick == Pick::all)
          frames.insert(frames.end(), run.begin(), run.end());
        else if (pick == Pick::most_closed)
          frames.push_back(*std::min_element(run.begin(), run.end(), by_opening));
        else
          frames.push_back(*std::max_element(run.begin(), run.end(), by_opening));
      }
      begin = end;
    }
  }
  return frames;
}

TEST(MouthGeometry, MeasuresDoNotDependOnThePose) {
  const face::AamModel& model = sample().model;
  const FaceGeometry geometry(model);
  const Eigen::VectorXd combined = sample().held_out_tracks[0].features.row(10).transpose();
  const MouthMeasures in_model = geometry.measures(combined);
  const MouthMeasures in_image =
      measure_mouth(geometry.image_points(combined, face::Similarity::from_pose(180, 0.2, 300, 200)), model.scheme);
  for (std::size_t i = 0; i < MouthMeasures::kCount; ++i)
    EXPECT_NEAR(in_model[i], in_image[i], 1e-9) << MouthMeasures::kNames[i];
  EXPECT_GT(in_model.width, 0.3);
  EXPECT_LT(in_model.width, 1.5);
}

TEST(MouthGeometry, CoincidentEyesAreAnError) {
  face::Points points = face::Points::Zero(23, 2);
  EXPECT_THROW(measure_mouth(points, face::PointScheme::paper23), Error);
  EXPECT_THROW(measure_mouth(face::Points::Zero(5, 2), face::PointScheme::paper23), Error);
}

class MouthCalibrationFile : public lipmotion::testing::TempDirTest {};

TEST_F(MouthCalibrationFile, PercentilesInOrderAndSavedExactly) {
  const MouthCalibration& c = calibration();
  for (const MeasureRange& r : c.ranges) {
    EXPECT_LE(r.p5, r.p50);
    EXPECT_LE(r.p50, r.p95);
  }
  EXPECT_LT(c.ranges[measure::opening].p5, c.ranges[measure::opening].p95);
  EXPECT_EQ(c.face_model_id, sample().model.id());
  c.save(temp("face.mouth.json"));
  const MouthCalibration back = MouthCalibration::load(temp("face.mouth.json"));
  for (std::size_t i = 0; i < MouthMeasures::kCount; ++i) EXPECT_EQ(back.ranges[i].p50, c.ranges[i].p50);
  EXPECT_EQ(back.frames, c.frames);
  lipmotion::testing::write_file(temp("bad.mouth.json"),
                                 "{\"format\": \"lipmotion-mouth-calibration\", \"version\": 1}");
  EXPECT_THROW(MouthCalibration::load(temp("bad.mouth.json")), Error);
  lipmotion::testing::write_file(temp("other.mouth.json"), "[1, 2");
  EXPECT_THROW(MouthCalibration::load(temp("other.mouth.json")), Error);
  EXPECT_THROW(MouthCalibration::load(temp("missing.mouth.json")), Error);
}

TEST_F(MouthCalibrationFile, KeepsEachPhonesMeanOpening) {
  const MouthCalibration& c = calibration();
  // The sample's tracks are labelled: every frame counts for its phone.
  std::size_t labelled = 0;
  for (const PhoneOpening& p : c.phones) labelled += p.frames;
  EXPECT_EQ(labelled, c.frames);
  const PhoneOpening& silence = c.phones[phonetics::kSilence];
  const PhoneOpening& open = c.phones[phonetics::parse_phone("AY")];
  ASSERT_GT(silence.frames, 0u);
  ASSERT_GT(open.frames, 0u);
  EXPECT_GT(open.opening, silence.opening);
  c.save(temp("face.mouth.json"));
  const MouthCalibration back = MouthCalibration::load(temp("face.mouth.json"));
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    EXPECT_EQ(back.phones[p].frames, c.phones[p].frames);
    EXPECT_EQ(back.phones[p].opening, c.phones[p].opening);
  }
}

TEST_F(MouthCalibrationFile, AVersionOneFileIsReadWithoutPhones) {
  const std::string measures = [] {
    std::string m;
    for (std::size_t i = 0; i < MouthMeasures::kCount; ++i)
      m +=
          fmt::format("{}\"{}\": {{\"p5\": 0.1, \"p50\": 0.2, \"p95\": 0.3}}", i ? ", " : "", MouthMeasures::kNames[i]);
    return m;
  }();
  const auto file = [&](int version, const std::string& phones) {
    return fmt::format(R"({{"format": "lipmotion-mouth-calibration", "version": {}, "face_model_id": "x",
                           "frames": 3, "tracks": 1, "closed_opening": 0.1, "measures": {{{}}}{}}})",
                       version, measures, phones);
  };
  lipmotion::testing::write_file(temp("v1.mouth.json"), file(1, ""));
  const MouthCalibration v1 = MouthCalibration::load(temp("v1.mouth.json"));
  for (const PhoneOpening& p : v1.phones) EXPECT_EQ(p.frames, 0u);
  lipmotion::testing::write_file(temp("v2.mouth.json"),
                                 file(2, R"(, "phones": {"AA": {"frames": 3, "opening": 0.2}})"));
  EXPECT_EQ(MouthCalibration::load(temp("v2.mouth.json")).phones[phonetics::parse_phone("AA")].frames, 3u);
  // Version 2 needs its phones, each a known phone with frames and a finite opening.
  for (const std::string& phones : {std::string(), std::string(R"(, "phones": [])"),
                                    std::string(R"(, "phones": {"QQ": {"frames": 3, "opening": 0.2}})"),
                                    std::string(R"(, "phones": {"AA": {"frames": 0, "opening": 0.2}})"),
                                    std::string(R"(, "phones": {"AA": {"frames": 3, "opening": -1}})"),
                                    std::string(R"(, "phones": {"AA": {"frames": 3}})")}) {
    lipmotion::testing::write_file(temp("bad.mouth.json"), file(2, phones));
    EXPECT_THROW(MouthCalibration::load(temp("bad.mouth.json")), Error) << phones;
  }
  lipmotion::testing::write_file(temp("v3.mouth.json"), file(3, ""));
  EXPECT_THROW(MouthCalibration::load(temp("v3.mouth.json")), Error);
}

// Held-out bilabial closures: the speaker's lips together give mouthClose near 1 and shape A.
TEST(MouthMapping, ClosedMouthIsMouthCloseAndShapeA) {
  const std::vector<MouthFrame> closures = phone_frames({"B", "P", "M"}, Pick::most_closed);
  ASSERT_GT(closures.size(), 20u);
  std::size_t closed = 0, shape_a = 0;
  for (const MouthFrame& closure : closures) {
    if (blendshape_weights(closure, calibration())[blendshape_index("MouthClose")] >= 0.9) ++closed;
    // The shape the mouth itself gives, with a phone that does not ask for a closure.
    const MouthFrame neutral{phonetics::parse_phone("AH"), closure.measures};
    if (choose_shapes({&neutral, 1}, calibration(), ShapeSet::parse("GHX"))[0] == MouthShape::A) ++shape_a;
  }
  EXPECT_GE(double(closed) / double(closures.size()), 0.6) << closed << " of " << closures.size();
  EXPECT_GE(double(shape_a) / double(closures.size()), 0.6) << shape_a << " of " << closures.size();
}

// Held-out open vowels at their most open frame: jawOpen high and, mostly, shape D.
TEST(MouthMapping, WideOpenVowelIsJawOpenAndShapeD) {
  const std::vector<MouthFrame> vowels = phone_frames({"AA", "AY", "AW", "AE"}, Pick::most_open);
  ASSERT_GE(vowels.size(), 10u);
  std::vector<double> jaw;
  std::size_t shape_d = 0;
  for (const MouthFrame& frame : vowels)
    jaw.push_back(blendshape_weights(frame, calibration())[blendshape_index("JawOpen")]);
  const std::vector<MouthShape> shapes = choose_shapes(vowels, calibration(), ShapeSet::parse("GHX"));
  for (const MouthShape s : shapes) shape_d += s == MouthShape::D;
  std::sort(jaw.begin(), jaw.end());
  EXPECT_GE(jaw[jaw.size() * 3 / 4], 0.7);
  EXPECT_GE(double(shape_d) / double(vowels.size()), 0.25) << shape_d << " of " << vowels.size();
}

TEST(MouthMapping, WeightsAreInRangeAndVisemesSumToOne) {
  for (const MouthFrame& frame : phone_frames({"SIL", "S", "UW", "AA", "M", "F", "L"}, Pick::all)) {
    const VisemeWeights v = viseme_weights(frame, calibration());
    double total = 0;
    for (const double w : v) {
      EXPECT_GE(w, 0.0);
      total += w;
    }
    EXPECT_NEAR(total, 1.0, 1e-9);
    for (const double w : blendshape_weights(frame, calibration())) {
      EXPECT_GE(w, 0.0);
      EXPECT_LE(w, 1.0);
    }
  }
}

// Every run of bilabial frames gets A somewhere, even when the mouth never quite closes; silence is X.
TEST(MouthMapping, EveryBilabialShowsAClosureAndSilenceIsX) {
  MouthCalibration c = calibration();
  MouthMeasures half_open;
  half_open.opening = 0.5 * (c.ranges[measure::opening].p5 + c.ranges[measure::opening].p95);
  half_open.width = c.ranges[measure::width].p50;
  const phonetics::PhoneId sil = phonetics::kSilence, b = phonetics::parse_phone("B"),
                           aa = phonetics::parse_phone("AA");
  std::vector<MouthFrame> frames = {{sil, half_open}, {b, half_open}, {b, half_open}, {aa, half_open}};
  frames[2].measures.opening *= 0.9;
  const std::vector<MouthShape> shapes = choose_shapes(frames, c, ShapeSet::parse("GHX"));
  EXPECT_EQ(shapes[0], MouthShape::X);
  EXPECT_EQ(shapes[2], MouthShape::A);
  EXPECT_NE(shapes[3], MouthShape::A);
  EXPECT_EQ(choose_shapes(frames, c, ShapeSet::parse(""))[0], MouthShape::A);
}

}  // namespace
}  // namespace lipmotion::exports
