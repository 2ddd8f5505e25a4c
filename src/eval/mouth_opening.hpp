// How far the lips open in three kinds of frame, measured in the face model's landmarks: the
// inner-lip opening of exports::MouthMeasures (the inner lips' gap over the outer eye-corner
// distance), averaged over the frames whose phone is an open vowel (AA AE AH AO AW AY), a
// bilabial (P B M) or silence (SIL, breath). The same measure for the real tracks and for each
// model's generated ones says whether a model opens the mouth as far as the speaker, closes it
// at bilabials and rests it in silence.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "export/face_geometry.hpp"
#include "track/track.hpp"

namespace lipmotion::eval {

enum class MouthFrame { open_vowel, bilabial, silence };
inline constexpr std::array<MouthFrame, 3> kMouthFrames = {MouthFrame::open_vowel, MouthFrame::bilabial,
                                                           MouthFrame::silence};
std::string_view mouth_frame_name(MouthFrame kind);  // "open_vowels", "bilabials", "silence"

struct MouthOpening {
  // Per kind, in kMouthFrames' order: the mean opening (NaN without such frames) and the frames.
  std::array<double, 3> mean{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::quiet_NaN()};
  std::array<std::size_t, 3> frames{};
  double of(MouthFrame kind) const { return mean[static_cast<std::size_t>(kind)]; }
};

// Over every sequence: the rows of features[i] are combined face parameters, phones[i] its
// frames' phones (as many).
MouthOpening mouth_opening(const exports::FaceGeometry& face, std::span<const FeatureMatrix> features,
                           std::span<const std::vector<phonetics::PhoneId>> phones);

}  // namespace lipmotion::eval
