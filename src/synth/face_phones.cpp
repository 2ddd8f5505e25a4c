#include "synth/face_phones.hpp"

#include <algorithm>

#include "core/log.hpp"

namespace lipmotion::synth {
namespace {

bool is_monophthong(phonetics::PhoneId phone) {
  const phonetics::Articulation& a = phonetics::articulation(phone);
  return a.stricture == 1.0 && !a.silent && !phonetics::diphthong_parts(phone);
}

}  // namespace

phonetics::PhoneArticulations speaker_articulations(const std::array<double, phonetics::kPhoneCount>& openings,
                                                    const std::array<bool, phonetics::kPhoneCount>& measured) {
  phonetics::PhoneArticulations table = phonetics::phone_articulations();
  double closed = 0.0, open = 0.0;
  int closures = 0;
  bool any_vowel = false;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!measured[p]) continue;
    const auto phone = static_cast<phonetics::PhoneId>(p);
    if (phonetics::closes_lips(table[p])) {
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
    if (!measured[p] || !(phonetics::is_consonant(table[p]) || is_monophthong(phone))) continue;
    table[p].openness = std::clamp((openings[p] - closed) / (open - closed), 0.0, 1.0);
  }
  return table;
}

phonetics::PhoneArticulations speaker_articulations(const exports::MouthCalibration& calibration,
                                                    const std::array<bool, phonetics::kPhoneCount>& fitted) {
  std::array<double, phonetics::kPhoneCount> openings{};
  std::array<bool, phonetics::kPhoneCount> measured{};
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    measured[p] = fitted[p] && calibration.phones[p].frames >= kMeasuredPhoneFrames;
    openings[p] = calibration.phones[p].opening;
  }
  return speaker_articulations(openings, measured);
}

void speak_as_speaker(SpeechOptions& speech, const dynamics::DynamicsModel& model,
                      const exports::MouthCalibration* calibration) {
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) speech.face_phones[p] = model.parents()[p] == p;
  speech.face_articulations =
      calibration ? speaker_articulations(*calibration, speech.face_phones) : phonetics::phone_articulations();
}

std::optional<exports::MouthCalibration> mouth_shapes_for(const face::AamModel& face,
                                                          const std::filesystem::path& face_model_file) {
  if (!std::filesystem::exists(exports::calibration_file_for(face_model_file))) {
    warn(
        "{} has no mouth calibration beside it: the speech's phones take the articulatory table's mouth shapes, "
        "not the speaker's (docs/PHONES.md)",
        face_model_file.string());
    return std::nullopt;
  }
  return exports::load_calibration_for(face, face_model_file);
}

}  // namespace lipmotion::synth
