#include "phonetics/articulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>

namespace lipmotion::phonetics {
namespace {

struct Entry {
  std::string_view phone;
  Articulation articulation;
};

constexpr bool V = true;  // voiced

// docs/PHONES.md, in the phone set's order; diphthongs are filled in from their parts.
// HH is a voiceless onset of the sound after it: its tract is nearly as open as a vowel's.
constexpr std::array<Entry, kPhoneCount> kTable = {{
    {"AA", {0.7, 1.0, 1.0, 0.0, V}},
    {"AE", {0.5, 1.0, 0.85, 0.0, V}},
    {"AH", {0.6, 1.0, 0.65, 0.0, V}},
    {"AO", {0.7, 1.0, 0.7, 0.7, V}},
    {"AW", {}},
    {"AY", {}},
    {"B", {0.0, 0.0, 0.0, 0.0, V}},
    {"CH", {0.4, 0.2, 0.1, 0.6}},
    {"D", {0.3, 0.0, 0.15, 0.0, V}},
    {"DH", {0.2, 0.4, 0.15, 0.0, V}},
    {"EH", {0.5, 1.0, 0.65, 0.0, V}},
    {"ER", {0.6, 1.0, 0.5, 0.4, V, false, false, true}},
    {"EY", {}},
    {"F", {0.1, 0.4, 0.1, 0.0}},
    {"G", {0.7, 0.0, 0.2, 0.0, V}},
    {"HH", {1.0, 0.85, 0.65, 0.0}},
    {"IH", {0.5, 1.0, 0.35, 0.0, V}},
    {"IY", {0.5, 1.0, 0.25, 0.0, V}},
    {"JH", {0.4, 0.2, 0.1, 0.6, V}},
    {"K", {0.7, 0.0, 0.2, 0.0}},
    {"L", {0.3, 0.7, 0.25, 0.0, V, false, true}},
    {"M", {0.0, 0.0, 0.0, 0.0, V, true}},
    {"N", {0.3, 0.0, 0.15, 0.0, V, true}},
    {"NG", {0.7, 0.0, 0.2, 0.0, V, true}},
    {"OW", {}},
    {"OY", {}},
    {"P", {0.0, 0.0, 0.0, 0.0}},
    {"R", {0.4, 0.7, 0.25, 0.4, V, false, false, true}},
    {"S", {0.3, 0.4, 0.1, 0.0}},
    {"SH", {0.4, 0.4, 0.1, 0.6}},
    {"T", {0.3, 0.0, 0.15, 0.0}},
    {"TH", {0.2, 0.4, 0.15, 0.0}},
    {"UH", {0.7, 1.0, 0.3, 0.9, V}},
    {"UW", {0.7, 1.0, 0.25, 1.0, V}},
    {"V", {0.1, 0.4, 0.1, 0.0, V}},
    {"W", {0.7, 0.7, 0.15, 1.0, V}},
    {"Y", {0.5, 0.7, 0.2, 0.0, V}},
    {"Z", {0.3, 0.4, 0.1, 0.0, V}},
    {"ZH", {0.4, 0.4, 0.1, 0.6, V}},
    {"SIL", {0.0, 0.0, 0.05, 0.0, false, false, false, false, true}},
    {"BR", {1.0, 0.7, 0.2, 0.0, false, false, false, false, true}},
}};

// In dependency order: OY's first part is OW.
constexpr std::array<std::array<PhoneId, 3>, 5> kDiphthongs = {{
    {4, 0, 33},    // AW: AA UW
    {5, 0, 17},    // AY: AA IY
    {12, 10, 17},  // EY: EH IY
    {24, 3, 33},   // OW: AO UW
    {25, 24, 17},  // OY: OW IY
}};

Articulation mean(const Articulation& a, const Articulation& b) {
  Articulation m = a;
  m.place = 0.5 * (a.place + b.place);
  m.stricture = 0.5 * (a.stricture + b.stricture);
  m.openness = 0.5 * (a.openness + b.openness);
  m.rounding = 0.5 * (a.rounding + b.rounding);
  return m;
}

PhoneArticulations build_table() {
  static_assert(kTable[4].phone == "AW" && kTable[25].phone == "OY" && kTable[38].phone == "ZH");
  PhoneArticulations table{};
  for (std::size_t p = 0; p < kPhoneCount; ++p) table[p] = kTable[p].articulation;
  for (const auto& [diphthong, first, second] : kDiphthongs) table[diphthong] = mean(table[first], table[second]);
  return table;
}

// Per Place, in its order: where the constriction is on the scale above, and how far the jaw
// and lips open for a closure there (the table's B, D, G, HH).
constexpr std::array<double, 14> kPlaceValue = {0.0, 0.1, 0.2, 0.3, 0.4,  0.4,  0.45,
                                                0.5, 0.5, 0.7, 0.7, 0.85, 0.95, 1.0};
constexpr std::array<double, 14> kClosureOpenness = {0.0, 0.1,  0.15, 0.15, 0.15, 0.15, 0.15,
                                                     0.2, 0.15, 0.15, 0.2,  0.2,  0.4,  0.65};

// Per Height, in its order: the table's IY, IH, (EY's parts' span), EH, AE, AA; lips protrude
// less as the jaw opens (UW, UH, OW, AO).
constexpr std::array<double, 7> kVowelOpenness = {0.25, 0.35, 0.5, 0.575, 0.65, 0.85, 1.0};
constexpr std::array<double, 7> kVowelRounding = {1.0, 0.9, 0.85, 0.8, 0.7, 0.65, 0.6};

std::size_t ordinal(auto value) { return static_cast<std::size_t>(value); }

double consonant_openness(Place place, Manner manner) {
  const bool sibilant_or_labiodental = place == Place::labiodental || place == Place::alveolar ||
                                       place == Place::postalveolar || place == Place::alveolopalatal;
  const bool lingual = place != Place::bilabial && place != Place::labiodental && place != Place::palatal &&
                       place != Place::labial_palatal && place != Place::labial_velar && place != Place::glottal;
  switch (manner) {
    case Manner::fricative:
    case Manner::affricate:
    case Manner::lateral_fricative:
      // The teeth nearly meet for a groove or a lip-teeth contact; lips nearly meet for a
      // bilabial fricative.
      if (sibilant_or_labiodental) return 0.1;
      if (place == Place::bilabial) return 0.05;
      return kClosureOpenness[ordinal(place)];
    case Manner::approximant:
    case Manner::lateral:
      return lingual ? std::max(0.25, kClosureOpenness[ordinal(place)]) : kClosureOpenness[ordinal(place)];
    default:
      return kClosureOpenness[ordinal(place)];
  }
}

double consonant_stricture(Place place, Manner manner) {
  if (place == Place::glottal && manner != Manner::stop) return 0.85;  // the tract is open: the table's HH
  switch (manner) {
    case Manner::stop:
    case Manner::nasal:
      return 0.0;
    case Manner::affricate:
      return 0.2;
    case Manner::fricative:
    case Manner::lateral_fricative:
      return 0.4;
    // A tap's one contact and a trill's beats are too brief for the face: between them the
    // tract is open as for an approximant.
    case Manner::tap:
    case Manner::trill:
    case Manner::approximant:
    case Manner::lateral:
      return 0.7;
  }
  return 0.0;
}

double consonant_rounding(Place place, Manner manner) {
  if (place == Place::labial_velar || place == Place::labial_palatal) return 1.0;
  const bool hissing = manner == Manner::fricative || manner == Manner::affricate;
  if (hissing && place == Place::postalveolar) return 0.6;  // the table's SH, CH
  if (hissing && place == Place::retroflex) return 0.4;
  return 0.0;
}

}  // namespace

Articulation consonant(Place place, Manner manner, bool voiced, bool rhotic) {
  Articulation a;
  a.place = kPlaceValue[ordinal(place)];
  a.stricture = consonant_stricture(place, manner);
  a.openness = consonant_openness(place, manner);
  a.rounding = consonant_rounding(place, manner);
  a.voiced = voiced;
  a.nasal = manner == Manner::nasal;
  a.lateral = manner == Manner::lateral || manner == Manner::lateral_fricative;
  a.rhotic = rhotic || manner == Manner::tap || manner == Manner::trill;
  return a;
}

Articulation vowel(Height height, Backness backness, bool rounded) {
  Articulation a;
  a.place = 0.5 + 0.1 * static_cast<double>(ordinal(backness));
  a.stricture = 1.0;
  a.openness = kVowelOpenness[ordinal(height)];
  a.rounding = rounded ? kVowelRounding[ordinal(height)] : 0.0;
  a.voiced = true;
  return a;
}

std::array<bool, kPhoneCount> all_phones() {
  std::array<bool, kPhoneCount> all{};
  all.fill(true);
  return all;
}

std::vector<PhoneId> nearest_phones(std::span<const Articulation> sounds,
                                    const std::array<bool, kPhoneCount>& available, const PhoneArticulations& table) {
  const auto is_vowel = [](const Articulation& a) { return a.stricture == 1.0 && !a.silent; };
  std::array<bool, kPhoneCount> speech = available;
  speech[kSilence] = speech[kBreath] = false;
  if (std::find(speech.begin(), speech.end(), true) == speech.end()) return {};
  // A diphthong phone is a movement between its parts: it stands only for two vowels.
  std::array<bool, kPhoneCount> monophthongs = speech;
  for (const auto& [diphthong, first, second] : kDiphthongs) monophthongs[diphthong] = false;
  const bool any_monophthong = std::find(monophthongs.begin(), monophthongs.end(), true) != monophthongs.end();
  // cost[i]: the cheapest phones for the first i sounds; the last phone and how many sounds it took.
  const std::size_t n = sounds.size();
  std::vector<double> cost(n + 1, std::numeric_limits<double>::infinity());
  std::vector<std::pair<PhoneId, std::size_t>> last(n + 1);
  cost[0] = 0.0;
  for (std::size_t i = 1; i <= n; ++i) {
    const PhoneId single =
        *nearest_phone(sounds[i - 1], is_vowel(sounds[i - 1]) && any_monophthong ? monophthongs : speech, table);
    cost[i] = cost[i - 1] + articulatory_distance(sounds[i - 1], table[single]) + kPhoneChangeCost;
    last[i] = {single, 1};
    if (i < 2 || !is_vowel(sounds[i - 2]) || !is_vowel(sounds[i - 1])) continue;
    for (const auto& [diphthong, first, second] : kDiphthongs) {
      if (!speech[diphthong]) continue;
      const double c = cost[i - 2] + articulatory_distance(sounds[i - 2], table[first]) +
                       articulatory_distance(sounds[i - 1], table[second]) + kPhoneChangeCost;
      if (c < cost[i]) {
        cost[i] = c;
        last[i] = {diphthong, 2};
      }
    }
  }
  std::vector<PhoneId> phones;
  for (std::size_t i = n; i > 0; i -= last[i].second) phones.push_back(last[i].first);
  std::reverse(phones.begin(), phones.end());
  phones.erase(std::unique(phones.begin(), phones.end()), phones.end());
  return phones;
}

const PhoneArticulations& phone_articulations() {
  static const PhoneArticulations table = build_table();
  return table;
}

const Articulation& articulation(PhoneId phone) {
  return phone_articulations()[phone < kPhoneCount ? phone : kSilence];
}

double articulatory_distance(const Articulation& a, const Articulation& b) {
  const auto differ = [](bool x, bool y) { return x != y ? 1.0 : 0.0; };
  return 3.0 * std::abs(a.place - b.place) + 3.0 * std::abs(a.stricture - b.stricture) +
         3.0 * std::abs(a.openness - b.openness) + 2.0 * std::abs(a.rounding - b.rounding) +
         0.2 * differ(a.voiced, b.voiced) + 0.6 * differ(a.nasal, b.nasal) + 0.4 * differ(a.lateral, b.lateral) +
         1.5 * differ(a.rhotic, b.rhotic) + 5.0 * differ(a.silent, b.silent);
}

bool closes_lips(const Articulation& a) { return a.place == 0.0 && a.stricture == 0.0 && !a.silent; }

bool is_consonant(const Articulation& a) { return a.stricture < 1.0 && !a.silent; }

std::optional<PhoneId> nearest_phone(const Articulation& target, const std::array<bool, kPhoneCount>& available,
                                     const PhoneArticulations& table) {
  const auto nearest = [&](auto allowed) {
    std::optional<PhoneId> best;
    double best_distance = 0.0;
    for (std::size_t p = 0; p < kPhoneCount; ++p) {
      if (!available[p] || !allowed(table[p])) continue;
      const double distance = articulatory_distance(target, table[p]);
      if (!best || distance < best_distance) {
        best = static_cast<PhoneId>(p);
        best_distance = distance;
      }
    }
    return best;
  };
  // A lip closure stays one, and a sound made elsewhere never becomes one, while the phones
  // allow: however a speaker's measured mouth places his phones' openness, a t must not show
  // closed lips (nor a p open ones). A sound at the lips that does not close them (a bilabial
  // fricative) may take either.
  std::optional<PhoneId> kept;
  if (closes_lips(target))
    kept = nearest([](const Articulation& a) { return closes_lips(a); });
  else if (target.place > 0.0 || target.silent)
    kept = nearest([](const Articulation& a) { return !closes_lips(a); });
  return kept ? kept : nearest([](const Articulation&) { return true; });
}

bool is_vocalic(PhoneId phone) {
  constexpr PhoneId kW = 35, kY = 36;
  return phone < kPhoneCount && (articulation(phone).stricture == 1.0 || phone == kW || phone == kY);
}

std::optional<std::pair<PhoneId, PhoneId>> diphthong_parts(PhoneId phone) {
  for (const auto& [diphthong, first, second] : kDiphthongs)
    if (diphthong == phone) return std::pair{first, second};
  return std::nullopt;
}

}  // namespace lipmotion::phonetics
