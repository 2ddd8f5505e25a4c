#include "synth/espeak_mnemonic.hpp"

#include <optional>
#include <variant>

namespace lipmotion::synth {
namespace {

struct Vowel {
  phonetics::Height height;
  phonetics::Backness backness;
  bool rounded;
};

struct Consonant {
  phonetics::Place place;
  phonetics::Manner manner;
  bool voiced;
  bool rhotic = false;
};

using Sound = std::variant<Vowel, Consonant>;

std::optional<Sound> base_letter(char c) {
  using H = phonetics::Height;
  using B = phonetics::Backness;
  using P = phonetics::Place;
  using M = phonetics::Manner;
  constexpr bool voiced = true, voiceless = false, rounded = true, spread = false;
  switch (c) {
    // Vowels.
    case 'i':
      return Vowel{H::close, B::front, spread};
    case 'I':
      return Vowel{H::near_close, B::front, spread};
    case 'e':
      return Vowel{H::close_mid, B::front, spread};
    case 'E':
      return Vowel{H::open_mid, B::front, spread};
    case '&':
      return Vowel{H::near_open, B::front, spread};
    case 'a':
      return Vowel{H::open, B::central, spread};
    case 'A':
      return Vowel{H::open, B::back, spread};
    case '0':
      return Vowel{H::open, B::back, rounded};
    case 'O':
      return Vowel{H::open_mid, B::back, rounded};
    case 'o':
      return Vowel{H::close_mid, B::back, rounded};
    case 'U':
      return Vowel{H::near_close, B::back, rounded};
    case 'u':
      return Vowel{H::close, B::back, rounded};
    case 'V':
      return Vowel{H::open_mid, B::back, spread};
    case '@':
      return Vowel{H::mid, B::central, spread};
    case '3':
      return Vowel{H::open_mid, B::central, spread};
    case 'y':
      return Vowel{H::close, B::front, rounded};
    case 'Y':
      return Vowel{H::close_mid, B::front, rounded};
    case 'W':
      return Vowel{H::open_mid, B::front, rounded};
    case '8':
      return Vowel{H::close_mid, B::central, rounded};
    case 'M':
      return Vowel{H::close, B::back, spread};
    // Stops and nasals.
    case 'p':
      return Consonant{P::bilabial, M::stop, voiceless};
    case 'b':
      return Consonant{P::bilabial, M::stop, voiced};
    case 't':
      return Consonant{P::alveolar, M::stop, voiceless};
    case 'd':
      return Consonant{P::alveolar, M::stop, voiced};
    case 'c':
      return Consonant{P::palatal, M::stop, voiceless};
    case 'J':
      return Consonant{P::palatal, M::stop, voiced};
    case 'k':
      return Consonant{P::velar, M::stop, voiceless};
    case 'g':
      return Consonant{P::velar, M::stop, voiced};
    case 'q':
      return Consonant{P::uvular, M::stop, voiceless};
    case '?':
      return Consonant{P::glottal, M::stop, voiceless};
    case 'm':
      return Consonant{P::bilabial, M::nasal, voiced};
    case 'n':
      return Consonant{P::alveolar, M::nasal, voiced};
    case 'N':
      return Consonant{P::velar, M::nasal, voiced};
    // Fricatives.
    case 'B':
      return Consonant{P::bilabial, M::fricative, voiced};
    case 'f':
    case 'F':
      return Consonant{P::labiodental, M::fricative, voiceless};
    case 'v':
      return Consonant{P::labiodental, M::fricative, voiced};
    case 'T':
      return Consonant{P::dental, M::fricative, voiceless};
    case 'D':
      return Consonant{P::dental, M::fricative, voiced};
    case 's':
      return Consonant{P::alveolar, M::fricative, voiceless};
    case 'z':
      return Consonant{P::alveolar, M::fricative, voiced};
    case 'S':
      return Consonant{P::postalveolar, M::fricative, voiceless};
    case 'Z':
      return Consonant{P::postalveolar, M::fricative, voiced};
    case 'C':
      return Consonant{P::palatal, M::fricative, voiceless};
    case 'x':
      return Consonant{P::velar, M::fricative, voiceless};
    case 'Q':
    case 'G':
      return Consonant{P::velar, M::fricative, voiced};
    case 'X':
      return Consonant{P::uvular, M::fricative, voiceless};
    case 'H':
      return Consonant{P::pharyngeal, M::fricative, voiceless};
    case 'h':
      return Consonant{P::glottal, M::fricative, voiceless};
    // Approximants, laterals, rhotics.
    case 'j':
      return Consonant{P::palatal, M::approximant, voiced};
    case 'w':
      return Consonant{P::labial_velar, M::approximant, voiced};
    case 'l':
      return Consonant{P::alveolar, M::lateral, voiced};
    case 'L':
      return Consonant{P::palatal, M::lateral, voiced};
    case 'r':
      return Consonant{P::alveolar, M::trill, voiced};
    case '*':
      return Consonant{P::alveolar, M::tap, voiced};
    case 'R':
      return Consonant{P::uvular, M::trill, voiced};
    default:
      return std::nullopt;
  }
}

// Marks that name a variant of the sound before (eSpeak's own distinctions of length, timing or
// allophone), not a different mouth.
bool is_variant_mark(char c) {
  return std::string_view("#/-!%=_\\:~+'").find(c) != std::string_view::npos || (c >= '1' && c <= '9');
}

bool is_stop(const Sound& sound) {
  const auto* c = std::get_if<Consonant>(&sound);
  return c != nullptr && c->manner == phonetics::Manner::stop && c->place != phonetics::Place::glottal;
}

bool is_fricative(const Sound& sound) {
  const auto* c = std::get_if<Consonant>(&sound);
  return c != nullptr && c->manner == phonetics::Manner::fricative && c->place != phonetics::Place::glottal;
}

// A modifier after `sound`; false when it means nothing for it.
bool modify(Sound& sound, char modifier) {
  auto* consonant = std::get_if<Consonant>(&sound);
  auto* vowel = std::get_if<Vowel>(&sound);
  switch (modifier) {
    case ';':  // palatalised: a hissing sound becomes alveolo-palatal, anything else keeps its place
      if (consonant != nullptr &&
          (consonant->manner == phonetics::Manner::fricative || consonant->manner == phonetics::Manner::affricate) &&
          (consonant->place == phonetics::Place::alveolar || consonant->place == phonetics::Place::postalveolar))
        consonant->place = phonetics::Place::alveolopalatal;
      return true;
    case '^':  // palatal ("n^" ɲ, "l^" ʎ, "J^" ʝ); on a vowel, a variant
      if (consonant != nullptr) {
        if (consonant->manner == phonetics::Manner::stop) consonant->manner = phonetics::Manner::fricative;
        consonant->place = phonetics::Place::palatal;
      }
      return true;
    case '.':  // retroflex; on a vowel (Mandarin's apical "i."), a variant
    case '`':
      if (consonant != nullptr) consonant->place = phonetics::Place::retroflex;
      return true;
    case '[':  // dental; on a vowel, a variant
      if (consonant != nullptr) consonant->place = phonetics::Place::dental;
      return true;
    case '"':  // a consonant at the uvula ("r\"" ʁ), a vowel centralised ("u\"" ʉ)
      if (consonant != nullptr) {
        consonant->place = phonetics::Place::uvular;
        if (consonant->manner == phonetics::Manner::trill) consonant->manner = phonetics::Manner::fricative;
        consonant->rhotic = true;
      }
      if (vowel != nullptr) vowel->backness = phonetics::Backness::central;
      return true;
    default:
      return is_variant_mark(modifier);
  }
}

phonetics::Articulation articulate(const Sound& sound) {
  if (const auto* v = std::get_if<Vowel>(&sound)) return phonetics::vowel(v->height, v->backness, v->rounded);
  const auto& c = std::get<Consonant>(sound);
  return phonetics::consonant(c.place, c.manner, c.voiced, c.rhotic);
}

}  // namespace

MnemonicSounds mnemonic_sounds(std::string_view mnemonic) {
  MnemonicSounds result;
  std::vector<Sound> sounds;
  for (std::size_t i = 0; i < mnemonic.size(); ++i) {
    const char c = mnemonic[i];
    // A digit after the first character numbers a variant ("E3", "R2", "t2"); only first is it
    // a vowel letter ("3" ɜ, "8" ɵ, "0" ɒ).
    if (i > 0 && c >= '0' && c <= '9') continue;
    // Aspiration after a stop or an affricate ("ph", "tsh") is breath, not another sound.
    if (c == 'h' && !sounds.empty() && std::holds_alternative<Consonant>(sounds.back()) &&
        (is_stop(sounds.back()) || std::get<Consonant>(sounds.back()).manner == phonetics::Manner::affricate))
      continue;
    if (auto sound = base_letter(c)) {
      if (!sounds.empty() && is_stop(sounds.back()) && is_fricative(*sound)) {
        // A stop released into a fricative: one affricate at the fricative's place ("tS", "pF").
        auto& affricate = std::get<Consonant>(*sound);
        affricate.manner = phonetics::Manner::affricate;
        sounds.back() = affricate;
      } else {
        sounds.push_back(*sound);
      }
      continue;
    }
    const bool understood = sounds.empty() ? (c == ';' || is_variant_mark(c) || c == '^') : modify(sounds.back(), c);
    if (!understood) result.not_understood += c;
  }
  for (const Sound& sound : sounds) result.sounds.push_back(articulate(sound));
  if (result.sounds.empty() && !result.not_understood.empty())
    result.sounds.push_back(phonetics::vowel(phonetics::Height::mid, phonetics::Backness::central, false));
  return result;
}

}  // namespace lipmotion::synth
