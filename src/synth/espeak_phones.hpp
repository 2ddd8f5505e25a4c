// eSpeak NG's English phoneme mnemonics (the names its phoneme events carry, e.g. "tS", "3:",
// "aI@") in the 41-phone set (docs/PHONES.md). The table follows CMUdict's conventions, so that a
// word eSpeak speaks gets the phones CMUdict would give it.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "phonetics/phone_set.hpp"

namespace lipmotion::synth {

// The phones one eSpeak phoneme stands for: usually one; two for eSpeak's r-coloured and
// centring diphthongs and syllabic consonants ("aI@" -> AY AH, "A@" -> AA R, "n-" -> AH N);
// none for a modifier that only colours the phone before it (";", a palatal glide).
// Pauses ("_", "_:", "_!" …) are SIL. Error naming the mnemonic for one the table lacks.
std::span<const PhoneId> espeak_phones(std::string_view mnemonic);

// Every mnemonic the table knows, for coverage checks.
std::vector<std::string_view> known_espeak_phonemes();

// True when `phone`, coming right after `previous` in one word, is the same sound eSpeak marks
// twice and CMUdict once: an R after ER or R ("3 r" in "alphandery", "A@ r" in "starry").
bool absorbed_after(PhoneId previous, PhoneId phone);

}  // namespace lipmotion::synth
