// The 41-phone set shared by every stage (docs/PHONES.md, "The phone set"): CMUdict's 39 phonemes without stress,
// then silence and breath. A PhoneId indexes kPhoneNames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace lipmotion::phonetics {

using PhoneId = std::uint8_t;

inline constexpr std::array<std::string_view, 41> kPhoneNames = {
    "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER",  "EY", "F",
    "G",  "HH", "IH", "IY", "JH", "K",  "L", "M",  "N", "NG", "OW", "OY",  "P",  "R",
    "S",  "SH", "T",  "TH", "UH", "UW", "V", "W",  "Y", "Z",  "ZH", "SIL", "BR"};

inline constexpr std::size_t kPhoneCount = kPhoneNames.size();
inline constexpr PhoneId kSilence = 39;
inline constexpr PhoneId kBreath = 40;
// "No label": a frame of a track made by the face model alone (written "-").
inline constexpr PhoneId kNoPhone = 255;

std::string_view phone_name(PhoneId id);  // "-" for kNoPhone

// Case-insensitive; strips CMUdict stress digits (AH0 -> AH); "sil", "sp", "pau" -> SIL;
// "-" -> kNoPhone. nullopt for anything else.
std::optional<PhoneId> find_phone(std::string_view label);
// As find_phone, but throws Error("unknown phone label 'X'") instead of returning nullopt.
PhoneId parse_phone(std::string_view label);

// core/edit_distance.hpp's Levenshtein distance between two phone sequences.
std::size_t phone_edit_distance(std::span<const PhoneId> a, std::span<const PhoneId> b);

}  // namespace lipmotion::phonetics
