// eSpeak NG's phoneme mnemonics (the names its phoneme events carry, e.g. "tS", "3:", "aI@") in
// the 41-phone set (docs/PHONES.md, "The phone set"). An English voice's phonemes go through a
// table that follows CMUdict's conventions, so that a word eSpeak speaks gets the phones CMUdict would give it;
// any other voice's become the phones nearest their articulation, read from the mnemonic
// (espeak_mnemonic.hpp, docs/PHONES.md). Every mnemonic maps: none is an error.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "phonetics/articulation.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::synth {

// The language a voice speaks, in the form eSpeak's language switches name it ("(fr)"): the
// voice's name without its variant and folder ("en-us+f3" -> "en-us", "roa/pt" -> "pt").
std::string voice_language(std::string_view voice);
// eSpeak's English languages ("en", "en-us", "en-gb-x-rp" …), whose phonemes take the English table.
bool is_english(std::string_view language);

struct EspeakPhones {
  // Usually one phone; two for eSpeak's r-coloured and centring diphthongs and syllabic
  // consonants ("aI@" -> AY AH, "A@" -> AA R, "n-" -> AH N) or a sequence its articulation
  // needs; none for a mark that only colours the phone before it (";", a palatal glide) and for
  // eSpeak's language switches ("(en)"). Pauses ("_", "_:", "_!", "||" …) are SIL.
  std::span<const phonetics::PhoneId> phones;
  // The phones are a fallback worth a warning: an English phoneme outside the English table
  // (eSpeak reading a foreign word in its own language: "o:" in "Москва"), or a mnemonic with
  // characters eSpeak's notation does not define (a guess from the rest).
  bool fallback = false;
};

// The phones of one eSpeak phoneme of `language` (valid for the program's life): English ones
// by the English table, any other by its articulation, as the nearest of `available` (the
// phones the speaker's face was fitted on), each phone as `face` has it (the speaker's own
// shapes, synth/face_phones.hpp, or the table). With the speaker's own shapes, an English
// consonant too becomes the nearest of his consonants as his face makes them (docs/PHONES.md,
// "The speaker's mouth shapes"); his vowels stay the table's. Thread-safe.
EspeakPhones espeak_phones(std::string_view mnemonic, std::string_view language = "en",
                           const std::array<bool, phonetics::kPhoneCount>& available = phonetics::all_phones(),
                           const phonetics::PhoneArticulations& face = phonetics::phone_articulations());

// A mnemonic some language's table gives another sound than eSpeak's notation says: that
// language's mnemonic, and the sound in the notation.
struct LanguageSound {
  std::string_view language;  // a language or the family before its first '-' ("pt" covers "pt-br")
  std::string_view mnemonic;
  std::string_view notation;
};
std::span<const LanguageSound> language_sounds();

// Every mnemonic the English table knows, for coverage checks.
std::vector<std::string_view> known_espeak_phonemes();

// True when `phone`, coming right after `previous` in one word, is the same sound eSpeak marks
// twice and CMUdict once: an R after ER or R ("3 r" in "alphandery", "A@ r" in "starry").
bool absorbed_after(phonetics::PhoneId previous, phonetics::PhoneId phone);

}  // namespace lipmotion::synth
