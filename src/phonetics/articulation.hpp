// How each of the 41 phones is made, as a handful of numbers the face can show: where the
// constriction is, how tight it is, how far the jaw and lips open, how rounded the lips are
// (docs/PHONES.md). One distance over them answers every "which phone is nearest" question:
// a phone the speaker never said backs off to the nearest one he did, and a phoneme of another
// language becomes the nearest of the 41.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "phonetics/phone_set.hpp"

namespace lipmotion::phonetics {

struct Articulation {
  // 0 lips, 0.1 lip and teeth, 0.2 teeth, 0.3 alveolar ridge, 0.4 behind it, 0.5 hard palate
  // (front vowels), 0.6 centre (central vowels), 0.7 soft palate (back vowels), 0.85 uvula,
  // 0.95 pharynx, 1 glottis.
  double place = 0.0;
  // 0 complete closure (stops, nasals), 0.2 affricate, 0.4 fricative, 0.7 approximant, 1 vowel.
  double stricture = 0.0;
  // Jaw and lip aperture: 0 lips closed, 0.25 close vowel, 0.5 close-mid, 0.65 open-mid, 1 open.
  double openness = 0.0;
  // Lip rounding and protrusion: 0 spread or neutral, 1 fully rounded.
  double rounding = 0.0;
  bool voiced = false;
  bool nasal = false;
  bool lateral = false;
  bool rhotic = false;
  bool silent = false;  // no speech sound: silence, breath

  bool operator==(const Articulation&) const = default;
};

// The table of docs/PHONES.md (a diphthong: the mean of its two parts).
const Articulation& articulation(PhoneId phone);

// Every phone's articulation, by id: the table above, or a speaker's own (synth/face_phones.hpp).
using PhoneArticulations = std::array<Articulation, kPhoneCount>;
const PhoneArticulations& phone_articulations();

// The lips pressed together (place 0, stricture 0: P B M), what a viewer sees first of all a
// face's consonants.
bool closes_lips(const Articulation& a);
// A speech sound narrower than a vowel (stricture below 1, not silence).
bool is_consonant(const Articulation& a);

// Weighted L1 distance: place, stricture, openness and rounding weigh most, being what the
// lips and jaw show; voicing least, being invisible.
double articulatory_distance(const Articulation& a, const Articulation& b);

// The phone nearest `target` among those with available[phone] set (ties: the lower id), each
// phone as `table` has it; nullopt when none is available. A sound that closes the lips (place 0,
// stricture 0) becomes a lip closure (P B M), and one made behind the lips never does, as long as
// `available` has a phone of the kind.
std::optional<PhoneId> nearest_phone(const Articulation& target, const std::array<bool, kPhoneCount>& available,
                                     const PhoneArticulations& table = phone_articulations());

// A vowel (stricture 1), or a glide W or Y whose open tract the preceding HH already takes.
bool is_vocalic(PhoneId phone);

// The two phones a diphthong moves between (AW: AA UW, AY: AA IY, EY: EH IY, OW: AO UW,
// OY: OW IY); nullopt for any other phone.
std::optional<std::pair<PhoneId, PhoneId>> diphthong_parts(PhoneId phone);

// Sounds of any language, by the IPA chart's coordinates, in the features above: the way a
// phoneme the 41 lack (a French front rounded vowel, a Polish alveolo-palatal) finds its
// nearest phones.
enum class Place {
  bilabial,
  labiodental,
  dental,
  alveolar,
  postalveolar,
  retroflex,
  alveolopalatal,
  palatal,
  labial_palatal,  // the glide of French "huit"
  labial_velar,    // w
  velar,
  uvular,
  pharyngeal,
  glottal
};
enum class Manner { stop, nasal, affricate, fricative, approximant, lateral, lateral_fricative, tap, trill };
enum class Height { close, near_close, close_mid, mid, open_mid, near_open, open };
enum class Backness { front, central, back };

// Taps and trills are rhotic, as is any other consonant when `rhotic` says so (the uvular
// fricative r of French and German).
Articulation consonant(Place place, Manner manner, bool voiced, bool rhotic = false);
Articulation vowel(Height height, Backness backness, bool rounded);

// The phones of `available` that are speech (not SIL or BR) nearest to a sequence of sounds
// (a speaker's fitted phones: what the face knows): each sound becomes its
// nearest phone (a vowel its nearest monophthong), and two vowels in a row may become one
// diphthong phone instead, when its two parts lie nearer them than a pair of phones does once
// the cost of a phone's movement is counted (kPhoneChangeCost). Repeats of a phone merge (a
// long vowel written twice). Each phone as `table` has it. Empty for no sounds, or no speech
// phone available.
std::vector<PhoneId> nearest_phones(std::span<const Articulation> sounds,
                                    const std::array<bool, kPhoneCount>& available,
                                    const PhoneArticulations& table = phone_articulations());

// Every phone available.
std::array<bool, kPhoneCount> all_phones();

// The cost of one more phone in nearest_phones: what going from one vowel to the next costs the
// face beyond their distances. One diphthong phone is one movement, two phones are two.
inline constexpr double kPhoneChangeCost = 0.5;

// The phone whose mouth is that of the vowel it precedes.
inline constexpr PhoneId kAspirate = 15;  // HH

}  // namespace lipmotion::phonetics
