// The phone classes the face is told apart by: the exports by sound (the lips show the rest), the
// mouth-opening measures and the dynamics models' audio conditioning by how the mouth opens.
#pragma once

#include <algorithm>
#include <initializer_list>
#include <string_view>

#include "phonetics/phone_set.hpp"

namespace lipmotion::phonetics {

inline bool is_silence(PhoneId phone) { return phone == kSilence || phone == kBreath || phone == kNoPhone; }
inline bool is_phone(PhoneId phone, std::initializer_list<std::string_view> names) {
  return phone != kNoPhone && std::find(names.begin(), names.end(), phone_name(phone)) != names.end();
}
// The lips close for P, B and M.
inline bool is_bilabial(PhoneId phone) { return is_phone(phone, {"P", "B", "M"}); }
// The lower lip against the upper teeth: F and V.
inline bool is_labiodental(PhoneId phone) { return is_phone(phone, {"F", "V"}); }
// The vowels whose tongue is low, so the jaw and lips open widest (the diphthongs that start low).
inline bool is_open_vowel(PhoneId phone) { return is_phone(phone, {"AA", "AE", "AH", "AO", "AW", "AY"}); }

}  // namespace lipmotion::phonetics
