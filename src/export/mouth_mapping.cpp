#include "export/mouth_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.hpp"
#include "phonetics/phone_classes.hpp"

namespace lipmotion::exports {
namespace {

// The lips count as touching up to the speaker's closed opening, and as apart from this
// fraction of their range of opening above it.
constexpr double kContactBand = 0.1;
// Shape thresholds on how far apart the lips are and how rounded (docs/EXPORTS.md).
constexpr double kRoundedPucker = 0.8, kRoundedOpen = 0.7;
constexpr double kSmallOpening = 0.25, kWideOpening = 0.55;

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

MouthShape shape_of(const MouthFrame& frame, const MouthState& s) {
  if (phonetics::is_silence(frame.phone)) return MouthShape::X;
  if (phonetics::is_labiodental(frame.phone) && s.apart < kSmallOpening) return MouthShape::G;
  if (s.contact >= 0.5) return MouthShape::A;
  if (s.rounding >= kRoundedPucker && s.apart < kSmallOpening) return MouthShape::F;
  if (s.rounding >= kRoundedOpen && s.apart < kWideOpening) return MouthShape::E;
  if (s.apart >= kWideOpening) return MouthShape::D;
  if (phonetics::is_phone(frame.phone, {"L"})) return MouthShape::H;
  return s.apart >= kSmallOpening ? MouthShape::C : MouthShape::B;
}

// The viseme that a phone's sound makes, for the consonants whose difference the lips do not show.
int consonant_viseme(phonetics::PhoneId phone) {
  struct Class {
    int viseme;
    std::initializer_list<std::string_view> phones;
  };
  static const Class classes[] = {
      {2, {"F", "V"}}, {3, {"TH", "DH"}}, {4, {"T", "D"}}, {5, {"K", "G", "NG", "HH"}}, {6, {"CH", "JH", "SH", "ZH"}},
      {7, {"S", "Z"}}, {8, {"N", "L"}},   {9, {"R", "ER"}}};
  for (const Class& c : classes)
    if (phonetics::is_phone(phone, c.phones)) return c.viseme;
  return -1;
}

}  // namespace

MouthState mouth_state(const MouthMeasures& m, const MouthCalibration& c) {
  MouthState s;
  s.open = c.scaled(measure::opening, m.opening);
  const MeasureRange& opening = c.ranges[measure::opening];
  s.contact = clamp01(1.0 - (m.opening - c.closed_opening) / (kContactBand * (opening.p95 - opening.p5) + 1e-12));
  s.apart = clamp01((m.opening - c.closed_opening) / std::max(opening.p95 - c.closed_opening, 1e-9));
  s.rounding = 1.0 - c.scaled(measure::width, m.width);
  return s;
}

char shape_letter(MouthShape shape) { return "ABCDEFGHX"[static_cast<int>(shape)]; }

ShapeSet ShapeSet::parse(std::string_view letters) {
  ShapeSet set;
  set.g_ = set.h_ = set.x_ = false;
  for (const char letter : letters) {
    switch (letter) {
      case 'G':
      case 'g':
        set.g_ = true;
        break;
      case 'H':
      case 'h':
        set.h_ = true;
        break;
      case 'X':
      case 'x':
        set.x_ = true;
        break;
      default:
        throw UsageError(
            std::string("--extended-shapes takes the letters G, H and X (Rhubarb's extended shapes), not '") + letter +
            "'");
    }
  }
  return set;
}

bool ShapeSet::has(MouthShape shape) const {
  switch (shape) {
    case MouthShape::G:
      return g_;
    case MouthShape::H:
      return h_;
    case MouthShape::X:
      return x_;
    default:
      return true;
  }
}

MouthShape ShapeSet::nearest(MouthShape shape) const {
  if (has(shape)) return shape;
  return shape == MouthShape::H ? MouthShape::C : MouthShape::A;
}

std::vector<MouthShape> choose_shapes(std::span<const MouthFrame> frames, const MouthCalibration& calibration,
                                      const ShapeSet& set) {
  std::vector<MouthShape> shapes(frames.size());
  std::vector<MouthState> states(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    states[f] = mouth_state(frames[f].measures, calibration);
    shapes[f] = shape_of(frames[f], states[f]);
  }
  // Every bilabial closes the lips: the run's most closed frame shows it even where the
  // generated mouth stays short of the speaker's closed mouth.
  for (std::size_t begin = 0; begin < frames.size();) {
    if (!phonetics::is_bilabial(frames[begin].phone)) {
      ++begin;
      continue;
    }
    std::size_t end = begin;
    while (end < frames.size() && frames[end].phone == frames[begin].phone) ++end;
    const auto closest = std::min_element(states.begin() + std::ptrdiff_t(begin), states.begin() + std::ptrdiff_t(end),
                                          [](const MouthState& a, const MouthState& b) { return a.open < b.open; });
    shapes[std::size_t(closest - states.begin())] = MouthShape::A;
    begin = end;
  }
  for (MouthShape& shape : shapes) shape = set.nearest(shape);
  return shapes;
}

VisemeWeights viseme_weights(const MouthFrame& frame, const MouthCalibration& calibration) {
  const MouthState s = mouth_state(frame.measures, calibration);
  VisemeWeights w{};
  // The lips' contact is PP (sil in silence); the rest of the weight goes to the vowel visemes by
  // how near the mouth's opening and width are to each one's.
  w[phonetics::is_silence(frame.phone) ? 0 : 1] = s.contact;
  struct Prototype {
    int viseme;
    double open, width;
  };
  static constexpr Prototype prototypes[] = {
      {10, 0.9, 0.6}, {11, 0.5, 0.85}, {12, 0.3, 0.8}, {13, 0.6, 0.2}, {14, 0.25, 0.0}};
  constexpr double kWidth = 0.25;
  std::array<double, std::size(prototypes)> near{};
  const double width = 1.0 - s.rounding;
  for (std::size_t i = 0; i < near.size(); ++i) {
    const double d_open = s.open - prototypes[i].open, d_width = width - prototypes[i].width;
    near[i] = std::exp(-(d_open * d_open + d_width * d_width) / (2 * kWidth * kWidth));
  }
  const double total = std::accumulate(near.begin(), near.end(), 0.0);
  for (std::size_t i = 0; i < near.size(); ++i)
    w[std::size_t(prototypes[i].viseme)] += (1.0 - s.contact) * near[i] / total;
  // A consonant the lips do not tell apart takes half the weight from its sound.
  const int consonant = consonant_viseme(frame.phone);
  if (consonant >= 0) {
    for (double& v : w) v *= 0.5;
    w[std::size_t(consonant)] += 0.5;
  }
  return w;
}

BlendshapeWeights blendshape_weights(const MouthFrame& frame, const MouthCalibration& c) {
  const MouthMeasures& m = frame.measures;
  const MouthState s = mouth_state(m, c);
  BlendshapeWeights w{};
  const auto set = [&](std::string_view name, double value) { w[blendshape_index(name)] = clamp01(value); };
  set("JawOpen", s.open);
  set("MouthClose", s.contact);
  // Rounding: a funnel when the rounded lips are apart, a pucker when they nearly meet.
  const double apart = clamp01(s.apart / kSmallOpening);
  set("MouthFunnel", s.rounding * apart);
  set("MouthPucker", s.rounding * (1.0 - apart));
  const double smile_left = c.above_median(measure::corner_lift_left, m.corner_lift_left);
  const double smile_right = c.above_median(measure::corner_lift_right, m.corner_lift_right);
  const double stretch = c.above_median(measure::width, m.width);
  set("MouthSmileLeft", smile_left);
  set("MouthSmileRight", smile_right);
  set("MouthFrownLeft", c.below_median(measure::corner_lift_left, m.corner_lift_left));
  set("MouthFrownRight", c.below_median(measure::corner_lift_right, m.corner_lift_right));
  set("MouthStretchLeft", stretch * (1.0 - smile_left));
  set("MouthStretchRight", stretch * (1.0 - smile_right));
  // Closed lips pressed thinner than usual; thinner still, rolled in.
  const double thin = c.below_median(measure::outer_height, m.outer_height);
  set("MouthPressLeft", s.contact * thin);
  set("MouthPressRight", s.contact * thin);
  set("MouthRollLower", s.contact * c.below_median(measure::lower_lip, m.lower_lip));
  set("MouthRollUpper", s.contact * c.below_median(measure::upper_lip, m.upper_lip));
  set("MouthLowerDownLeft", c.above_median(measure::lower_drop_left, m.lower_drop_left));
  set("MouthLowerDownRight", c.above_median(measure::lower_drop_right, m.lower_drop_right));
  set("MouthUpperUpLeft", c.above_median(measure::upper_raise_left, m.upper_raise_left));
  set("MouthUpperUpRight", c.above_median(measure::upper_raise_right, m.upper_raise_right));
  return w;
}

}  // namespace lipmotion::exports
