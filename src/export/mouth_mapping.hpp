// From a frame's mouth (its measures scaled by the speaker's calibration) and its phone to the
// three vocabularies animators use: Rhubarb Lip Sync's mouth shapes, the OVR/Meta visemes and
// ARKit's mouth and jaw blendshapes. The rules are in docs/EXPORTS.md.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "export/mouth_calibration.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::exports {

struct MouthFrame {
  phonetics::PhoneId phone = phonetics::kNoPhone;
  MouthMeasures measures;
};

// The mouth's state in [0, 1] on the speaker's own scale: the quantities every mapping uses.
struct MouthState {
  double contact = 0;   // lips touching: 1 at the speaker's closed mouth, 0 once clearly apart
  double open = 0;      // inner-lip opening, 0 at the speaker's 5th percentile … 1 at their 95th
  double apart = 0;     // the lips apart beyond the speaker's closed mouth, 0 closed … 1 wide open
  double rounding = 0;  // 1 at the speaker's narrowest mouth … 0 at their widest
};
MouthState mouth_state(const MouthMeasures& m, const MouthCalibration& calibration);

// Rhubarb Lip Sync's shapes: A–F basic, G H X extended.
enum class MouthShape { A, B, C, D, E, F, G, H, X };
char shape_letter(MouthShape shape);

// Which extended shapes to use, as Rhubarb's --extendedShapes spells them ("GHX", "GX", "" …).
class ShapeSet {
 public:
  static ShapeSet parse(std::string_view letters);  // UsageError for a letter other than G, H, X
  bool has(MouthShape shape) const;
  // The closest shape in the set (Rhubarb's rule: G -> A, H -> C, X -> A when left out).
  MouthShape nearest(MouthShape shape) const;

 private:
  bool g_ = true, h_ = true, x_ = true;
};

// One shape per frame. A frame of silence is X; lips in contact are A; a run of bilabial frames
// (P B M) gets A at least where its mouth is most closed, so that every closure shows; otherwise
// the mouth's rounding and opening choose among F, E, D, C and B, and the phone refines B/C to
// G (F V) and H (L). Shapes outside `set` become their nearest.
std::vector<MouthShape> choose_shapes(std::span<const MouthFrame> frames, const MouthCalibration& calibration,
                                      const ShapeSet& set);

// The 15 OVR visemes, in their order, and one frame's weights (summing to 1).
inline constexpr std::array<std::string_view, 15> kVisemeNames = {"sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS",
                                                                  "nn",  "RR", "aa", "E",  "ih", "oh", "ou"};
using VisemeWeights = std::array<double, kVisemeNames.size()>;
VisemeWeights viseme_weights(const MouthFrame& frame, const MouthCalibration& calibration);

// ARKit's 52 blendshapes in Live Link Face's column order; the mouth and jaw ones are set, the
// eyes', brows', cheeks', nose's and tongue's stay 0.
inline constexpr std::array<std::string_view, 52> kBlendshapeNames = {"EyeBlinkLeft",
                                                                      "EyeLookDownLeft",
                                                                      "EyeLookInLeft",
                                                                      "EyeLookOutLeft",
                                                                      "EyeLookUpLeft",
                                                                      "EyeSquintLeft",
                                                                      "EyeWideLeft",
                                                                      "EyeBlinkRight",
                                                                      "EyeLookDownRight",
                                                                      "EyeLookInRight",
                                                                      "EyeLookOutRight",
                                                                      "EyeLookUpRight",
                                                                      "EyeSquintRight",
                                                                      "EyeWideRight",
                                                                      "JawForward",
                                                                      "JawRight",
                                                                      "JawLeft",
                                                                      "JawOpen",
                                                                      "MouthClose",
                                                                      "MouthFunnel",
                                                                      "MouthPucker",
                                                                      "MouthRight",
                                                                      "MouthLeft",
                                                                      "MouthSmileLeft",
                                                                      "MouthSmileRight",
                                                                      "MouthFrownLeft",
                                                                      "MouthFrownRight",
                                                                      "MouthDimpleLeft",
                                                                      "MouthDimpleRight",
                                                                      "MouthStretchLeft",
                                                                      "MouthStretchRight",
                                                                      "MouthRollLower",
                                                                      "MouthRollUpper",
                                                                      "MouthShrugLower",
                                                                      "MouthShrugUpper",
                                                                      "MouthPressLeft",
                                                                      "MouthPressRight",
                                                                      "MouthLowerDownLeft",
                                                                      "MouthLowerDownRight",
                                                                      "MouthUpperUpLeft",
                                                                      "MouthUpperUpRight",
                                                                      "BrowDownLeft",
                                                                      "BrowDownRight",
                                                                      "BrowInnerUp",
                                                                      "BrowOuterUpLeft",
                                                                      "BrowOuterUpRight",
                                                                      "CheekPuff",
                                                                      "CheekSquintLeft",
                                                                      "CheekSquintRight",
                                                                      "NoseSneerLeft",
                                                                      "NoseSneerRight",
                                                                      "TongueOut"};
using BlendshapeWeights = std::array<double, kBlendshapeNames.size()>;
// The index of a name in kBlendshapeNames (compile-time lookups for the mapping and the tests).
constexpr std::size_t blendshape_index(std::string_view name) {
  for (std::size_t i = 0; i < kBlendshapeNames.size(); ++i)
    if (kBlendshapeNames[i] == name) return i;
  return kBlendshapeNames.size();
}
BlendshapeWeights blendshape_weights(const MouthFrame& frame, const MouthCalibration& calibration);

}  // namespace lipmotion::exports
