// The mouth's measures in one face's landmarks (23 or 68 points): how open, wide, rounded and
// pressed it is, in the face's own frame (the line through the outer eye corners is horizontal)
// and in units of the outer eye-corner distance, so that they do not depend on where the face
// is in the image, its size or its tilt.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

#include "face/landmarks.hpp"

namespace lipmotion::exports {

// "Left" and "right" are the subject's (ARKit's convention): the subject's left is the image's
// right in a frontal, unmirrored video (iBUG 54 is the left mouth corner).
struct MouthMeasures {
  double opening = 0;       // inner lips apart (iBUG 66 below 62); ≤ 0 when they touch or overlap
  double width = 0;         // mouth corner to corner (48 to 54)
  double outer_height = 0;  // outer lips, top to bottom (51 to 57)
  double upper_lip = 0;     // the upper lip's visible thickness (51 to 62)
  double lower_lip = 0;     // the lower lip's (66 to 57)
  double corner_lift_left = 0, corner_lift_right = 0;  // a corner above the lips' centre line
  double upper_raise_left = 0, upper_raise_right = 0;  // the upper lip (52, 50) above its corner
  double lower_drop_left = 0, lower_drop_right = 0;    // the lower lip (56, 58) below its corner

  static constexpr std::size_t kCount = 11;
  static constexpr std::array<std::string_view, kCount> kNames = {"opening",           "width",
                                                                  "outer_height",      "upper_lip",
                                                                  "lower_lip",         "corner_lift_left",
                                                                  "corner_lift_right", "upper_raise_left",
                                                                  "upper_raise_right", "lower_drop_left",
                                                                  "lower_drop_right"};
  // The measures by index, in kNames' order (the calibration keeps one range per index).
  double& operator[](std::size_t i);
  double operator[](std::size_t i) const { return const_cast<MouthMeasures&>(*this)[i]; }
};

// Indices of the measures, in kNames' order.
namespace measure {
inline constexpr std::size_t opening = 0, width = 1, outer_height = 2, upper_lip = 3, lower_lip = 4,
                             corner_lift_left = 5, corner_lift_right = 6, upper_raise_left = 7, upper_raise_right = 8,
                             lower_drop_left = 9, lower_drop_right = 10;
}

// The measures of `points` (the scheme's 23 or 68 points, in any frame: image pixels or the
// shape model's normalised frame). Error when the eye corners coincide.
MouthMeasures measure_mouth(const face::Points& points, face::PointScheme scheme);

}  // namespace lipmotion::exports
