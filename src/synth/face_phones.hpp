// The speaker's own phones as the choice of another language's phones sees them
// (docs/PHONES.md, "The speaker's mouth shapes"). The articulatory table guesses how far the jaw
// and lips open for a consonant; a speaker's face opens for each as his speech taught it (a
// velar stop after an open vowel, a sibilant with the teeth apart). So another language's
// consonant goes to the speaker's consonant whose measured mouth is nearest, not to the one the
// table calls so: of T and D, or S and Z, the one this face shows as the sound's; and a vowel to
// his vowel that opens his mouth as far as its height says.
//
// The mouth is measured on the speaker's tracked frames (the mean opening of each phone's
// frames, kept in the mouth calibration), not on what a dynamics model draws: those are data,
// and stay where they are when a model is retrained on nearly the same tracks.
#pragma once

#include <array>
#include <filesystem>
#include <optional>

#include "dynamics/model.hpp"
#include "export/mouth_calibration.hpp"
#include "phonetics/articulation.hpp"
#include "synth/speech.hpp"

namespace lipmotion::synth {

// A phone's mean opening counts when the tracks hold at least this many of its frames (a few
// occurrences); a rarer phone keeps the table's openness.
inline constexpr std::size_t kMeasuredPhoneFrames = 20;

// The table, with the openness of each measured consonant and monophthong taken from the
// speaker's mouth: its opening on the table's scale, 0 at the mean opening of the measured
// bilabial closures (P B M) and 1 at the most open measured monophthong, clamped to [0, 1]. A
// vowel of another language then goes to the speaker's vowel that opens his mouth as far as its
// height says (close i to the least open of his front vowels). Diphthongs keep the table's (the
// mean of their parts), as do silence and what `measured` leaves out. The table itself when no
// bilabial or no vowel is measured, or the most open vowel opens no more than the closures.
phonetics::PhoneArticulations speaker_articulations(const std::array<double, phonetics::kPhoneCount>& openings,
                                                    const std::array<bool, phonetics::kPhoneCount>& measured);

// speaker_articulations of the calibration's phone openings, for the phones of `fitted` with at
// least kMeasuredPhoneFrames frames.
phonetics::PhoneArticulations speaker_articulations(const exports::MouthCalibration& calibration,
                                                    const std::array<bool, phonetics::kPhoneCount>& fitted);

// `speech` made to speak for this speaker: eSpeak's phonemes go to the phones `model` was fitted
// on (not to those it backs off), as his face makes them (speaker_articulations of `calibration`,
// the face model's mouth calibration). Without a calibration, or one without phone openings
// (version 1), the phones keep the table's articulations.
void speak_as_speaker(SpeechOptions& speech, const dynamics::DynamicsModel& model,
                      const exports::MouthCalibration* calibration);

// The mouth calibration beside `face_model_file` (exports::load_calibration_for), or none, with a
// warning that the speech's phones take the table's mouth shapes, when there is no such file.
std::optional<exports::MouthCalibration> mouth_shapes_for(const face::AamModel& face,
                                                          const std::filesystem::path& face_model_file);

}  // namespace lipmotion::synth
