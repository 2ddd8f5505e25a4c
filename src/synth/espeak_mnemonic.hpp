// What an eSpeak NG phoneme mnemonic says about its sound. eSpeak names its phonemes in one
// ASCII notation across languages (after Kirshenbaum's ASCII IPA): a base letter ("S" ʃ, "Y" ø,
// "C" ç), modifiers after it (":" long, "~" nasal, ";" palatalised, "." retroflex, "[" dental,
// "\"" uvular or centralised, "h" aspirated after a stop) and variant marks that do not change
// the sound the face shows ("#", "/", "-", digits …). Two vowels in one mnemonic are a diphthong,
// a stop and a fricative an affricate ("ts", "pF").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "phonetics/articulation.hpp"

namespace lipmotion::synth {

struct MnemonicSounds {
  std::vector<phonetics::Articulation> sounds;  // in order; empty for a mark that only colours the phone before (";")
  std::string not_understood;                   // characters the notation does not define, in order
};

// The sounds a mnemonic names. Characters outside the notation are skipped and listed in
// `not_understood`; a mnemonic of nothing but such characters is a mid central vowel (schwa),
// the most neutral guess.
MnemonicSounds mnemonic_sounds(std::string_view mnemonic);

}  // namespace lipmotion::synth
