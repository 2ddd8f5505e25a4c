#include "synth/face_phones.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "core/error.hpp"
#include "export/face_geometry.hpp"

namespace lipmotion::synth {
namespace {

// A phone held long enough for the generated mouth to reach it, between silences as long.
constexpr double kHeldSeconds = 0.2;

bool is_monophthong(phonetics::PhoneId phone) {
  const phonetics::Articulation& a = phonetics::articulation(phone);
  return a.stricture == 1.0 && !a.silent && !phonetics::diphthong_parts(phone);
}

}  // namespace

std::array<double, phonetics::kPhoneCount> held_phone_openings(const dynamics::DynamicsModel& model,
                                                               const face::AamModel& aam,
                                                               dynamics::Generation generation) {
  if (aam.parameter_count() != model.dim())
    throw Error(fmt::format("the face model has {} parameters, the dynamics model generates {}", aam.parameter_count(),
                            model.dim()));
  const exports::FaceGeometry geometry(aam);
  const auto held = static_cast<std::ptrdiff_t>(std::max(1.0, std::round(kHeldSeconds * model.fps().value())));
  std::array<double, phonetics::kPhoneCount> openings{};
  std::vector<phonetics::PhoneId> phones(static_cast<std::size_t>(3 * held), phonetics::kSilence);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (model.parents()[p] != p) continue;
    std::fill(phones.begin() + held, phones.begin() + 2 * held, static_cast<phonetics::PhoneId>(p));
    const FeatureMatrix frames = model.most_likely(phones, generation);
    double sum = 0.0;
    for (Eigen::Index f = held; f < 2 * held; ++f) sum += geometry.measures(frames.row(f).transpose()).opening;
    openings[p] = sum / static_cast<double>(held);
  }
  return openings;
}

phonetics::PhoneArticulations speaker_articulations(const std::array<double, phonetics::kPhoneCount>& openings,
                                                    const std::array<bool, phonetics::kPhoneCount>& fitted) {
  phonetics::PhoneArticulations table = phonetics::phone_articulations();
  double closed = 0.0, open = 0.0;
  int closures = 0;
  bool any_vowel = false;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!fitted[p]) continue;
    const auto phone = static_cast<phonetics::PhoneId>(p);
    if (table[p].place == 0.0 && table[p].stricture == 0.0 && !table[p].silent) {
      closed += openings[p];
      ++closures;
    }
    if (is_monophthong(phone)) {
      open = any_vowel ? std::max(open, openings[p]) : openings[p];
      any_vowel = true;
    }
  }
  if (closures == 0 || !any_vowel) return table;
  closed /= closures;
  if (!(open > closed)) return table;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const auto phone = static_cast<phonetics::PhoneId>(p);
    const bool consonant = table[p].stricture < 1.0 && !table[p].silent;
    if (!fitted[p] || !(consonant || is_monophthong(phone))) continue;
    table[p].openness = std::clamp((openings[p] - closed) / (open - closed), 0.0, 1.0);
  }
  return table;
}

void speak_as_speaker(SpeechOptions& speech, const dynamics::DynamicsModel& model, const face::AamModel& aam,
                      dynamics::Generation generation) {
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) speech.face_phones[p] = model.parents()[p] == p;
  speech.face_articulations = speaker_articulations(held_phone_openings(model, aam, generation), speech.face_phones);
}

}  // namespace lipmotion::synth
