// The speaker's own phones as the choice of another language's phones sees them
// (docs/PHONES.md, "The speaker's mouth shapes"). The articulatory table guesses how far the jaw
// and lips open for a consonant; a speaker's face opens for each as his speech taught it (a
// velar stop after an open vowel, a sibilant with the teeth apart). So another language's
// consonant goes to the speaker's consonant whose measured mouth is nearest, not to the one the
// table calls so: of T and D, or S and Z, the one this face shows as the sound's; and a vowel to
// his vowel that opens his mouth as far as its height says.
#pragma once

#include <array>

#include "dynamics/model.hpp"
#include "face/aam_model.hpp"
#include "phonetics/articulation.hpp"
#include "synth/speech.hpp"

namespace lipmotion::synth {

// The mouth's opening (exports::MouthMeasures::opening, in eye-corner distances) over the frames
// of each fitted phone held between silences, as the model generates it on this face; 0 for a
// phone the model backs off. Error when the face model's parameters are not the model's.
std::array<double, phonetics::kPhoneCount> held_phone_openings(const dynamics::DynamicsModel& model,
                                                               const face::AamModel& aam,
                                                               dynamics::Generation generation);

// The table, with the openness of each fitted consonant and monophthong measured: its opening
// on the table's scale, 0 at the mean opening of the fitted bilabial closures (P B M) and 1 at
// the most open fitted monophthong, clamped to [0, 1]. A vowel of another language then goes to
// the speaker's vowel that opens his mouth as far as its height says (close i to the least open
// of his front vowels). Diphthongs keep the table's (the mean of their parts), as do silence and
// what `fitted` leaves out. The table itself when no bilabial or no vowel is fitted, or the
// most open vowel opens no more than the closures.
phonetics::PhoneArticulations speaker_articulations(const std::array<double, phonetics::kPhoneCount>& openings,
                                                    const std::array<bool, phonetics::kPhoneCount>& fitted);

// `speech` made to speak for this speaker: eSpeak's phonemes go to the phones `model` was fitted
// on (not to those it backs off), as his face makes them when `generation` draws them
// (speaker_articulations of held_phone_openings). Errors as held_phone_openings.
void speak_as_speaker(SpeechOptions& speech, const dynamics::DynamicsModel& model, const face::AamModel& aam,
                      dynamics::Generation generation);

}  // namespace lipmotion::synth
