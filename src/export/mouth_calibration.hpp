// The range of one speaker's mouth, from their own tracked frames: for each measure
// (mouth_geometry.hpp) its 5th, 50th and 95th percentile over every frame of the tracks. The
// exports scale each measure by it, so that "closed", "wide open" and "rounded" mean what they
// mean for this face (docs/EXPORTS.md).
//
// It also keeps how far the mouth opens, on average, in each phone's frames: the speaker's own
// mouth shapes, by which another language's phonemes find his phones (synth/face_phones.hpp).
//
// Stored beside the face model it was made for, as FACE.mouth.json (face.aam -> face.mouth.json):
//   {"format": "lipmotion-mouth-calibration", "version": 2, "face_model_id": "fnv1a64:…",
//    "frames": N, "tracks": K, "closed_opening": …,
//    "measures": {"opening": {"p5": …, "p50": …, "p95": …}, …},
//    "phones": {"AA": {"frames": n, "opening": …}, …}}
// Version 1 (without "phones") is still read.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "export/face_geometry.hpp"
#include "phonetics/phone_set.hpp"
#include "track/track.hpp"

namespace lipmotion::exports {

// The version of the calibration file, and of what calibrate_mouth makes of the same tracks.
inline constexpr int kMouthCalibrationVersion = 2;

struct MeasureRange {
  double p5 = 0, p50 = 0, p95 = 1;
};

// The mean opening (MouthMeasures::opening) over the frames the tracks label with one phone.
struct PhoneOpening {
  std::size_t frames = 0;  // 0: the tracks never say the phone
  double opening = 0;
};

struct MouthCalibration {
  std::array<MeasureRange, MouthMeasures::kCount> ranges;
  // The opening at which this speaker's lips count as closed: the 75th percentile of the least
  // opening of each run of bilabial frames (P B M) in the tracks, so that the speaker's own
  // closures read as closed; tracks without phones give the 5th percentile plus 8% of the range.
  double closed_opening = 0;
  std::string face_model_id;
  std::size_t frames = 0, tracks = 0;
  // By phone id; every entry's frames are 0 when the tracks had no phones, or the file is of
  // version 1.
  std::array<PhoneOpening, phonetics::kPhoneCount> phones{};

  // The measure placed in its range: 0 at the 5th percentile, 1 at the 95th, clamped to [0, 1].
  double scaled(std::size_t measure, double value) const;
  // How far above (below) its median, as a fraction of the way to the 95th (5th) percentile, in [0, 1].
  double above_median(std::size_t measure, double value) const;
  double below_median(std::size_t measure, double value) const;

  void save(const std::filesystem::path& file) const;  // atomically
  // Error naming the file when it is not a calibration (or not of this version).
  static MouthCalibration load(const std::filesystem::path& file);
};

// The calibration of `geometry`'s face over every frame of `tracks` (the face model's tracks of
// the speaker). Error when a track was made with another face model or has no frames.
MouthCalibration calibrate_mouth(const FaceGeometry& geometry, const std::vector<track::Track>& tracks);

// Where the calibration of the face model `face_model_file` is kept: FACE.mouth.json beside it.
std::filesystem::path calibration_file_for(const std::filesystem::path& face_model_file);
// The face model's calibration: its file, checked to be this model's. Error naming the file,
// and saying how to make it, when there is none.
MouthCalibration load_calibration_for(const face::AamModel& model, const std::filesystem::path& face_model_file);

}  // namespace lipmotion::exports
