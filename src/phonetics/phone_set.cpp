#include "phonetics/phone_set.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "core/edit_distance.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::phonetics {

std::string_view phone_name(PhoneId id) {
  if (id < kPhoneCount) return kPhoneNames[id];
  return "-";
}

std::optional<PhoneId> find_phone(std::string_view label) {
  label = trim(label);
  if (label == "-") return kNoPhone;
  std::string upper = to_upper(label);
  if (upper.size() > 1 && upper.back() >= '0' && upper.back() <= '2') upper.pop_back();
  if (upper == "SP" || upper == "PAU") return kSilence;
  for (std::size_t i = 0; i < kPhoneCount; ++i) {
    if (kPhoneNames[i] == upper) return static_cast<PhoneId>(i);
  }
  return std::nullopt;
}

PhoneId parse_phone(std::string_view label) {
  if (const auto id = find_phone(label)) return *id;
  throw Error("unknown phone label '" + shorten(label) + "'");
}

std::size_t phone_edit_distance(std::span<const PhoneId> a, std::span<const PhoneId> b) { return edit_distance(a, b); }

}  // namespace lipmotion::phonetics
