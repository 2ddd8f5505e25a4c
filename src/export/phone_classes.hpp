// The phone classes the exports tell apart by sound (the lips show the rest).
#pragma once

#include <algorithm>
#include <initializer_list>
#include <string_view>

#include "phonetics/phone_set.hpp"

namespace lipmotion::exports {

inline bool is_silence(phonetics::PhoneId phone) {
  return phone == phonetics::kSilence || phone == phonetics::kBreath || phone == phonetics::kNoPhone;
}
inline bool is_phone(phonetics::PhoneId phone, std::initializer_list<std::string_view> names) {
  return phone != phonetics::kNoPhone &&
         std::find(names.begin(), names.end(), phonetics::phone_name(phone)) != names.end();
}
// The lips close for P, B and M.
inline bool is_bilabial(phonetics::PhoneId phone) { return is_phone(phone, {"P", "B", "M"}); }
// The vowels whose tongue is low, so the jaw and lips open widest (the diphthongs that start low).
inline bool is_open_vowel(phonetics::PhoneId phone) { return is_phone(phone, {"AA", "AE", "AH", "AO", "AW", "AY"}); }

}  // namespace lipmotion::exports
