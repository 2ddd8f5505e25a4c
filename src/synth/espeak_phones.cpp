#include "synth/espeak_phones.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/text.hpp"
#include "synth/espeak_mnemonic.hpp"

namespace lipmotion::synth {
namespace {

// One row: eSpeak mnemonic, then up to two phones (empty names are unused slots). The inventory
// is every phoneme the en-us voice emits when it speaks each of CMUdict's 125,945 base words,
// plus what sentences add ("@2", "_|"), plus what eSpeak's other English voices (en-gb,
// en-gb-scotland, en-gb-x-rp, en-029, en-us-nyc, en-gb-x-gbclan, en-gb-x-gbcwmd) emit for every
// 50th of those words and 500 common ones. Choices follow CMUdict, checked word by word:
//   * eSpeak splits r-coloured vowels; CMUdict writes vowel + R ("A@" start -> AA R, "o@"/"O@"
//     force/north -> AO R, "e@" square -> EH R, "i@3" near -> IH R, "U@" cure -> UH R), and a
//     plain "3"/"3:" is ER.
//   * reduced vowels: "@", "@2", "@-", "a#" (the a of "about") are AH; "I#", "I2" are IH; the
//     happy vowel "i" is IY.
//   * the en-us lot vowel "0" and "A:" are AA; the cloth vowel "O2" and "O:" are AO; "aa" (bath)
//     is AE, as in CMUdict's American entries.
//   * syllabic consonants "@L", "n-" are AH L, AH N (CMUdict's "bottle" B AA T AH L).
//   * the flap "t#", the alternative "t2" and the glottal stop "?" (in "button") are T.
//   * "r-" is the linking r of "colouring": R (after ER it is absorbed, see absorbed_after).
//   * regional ones: Scottish "IR", "VR" (the vowels of "birch", "bernadette" before their r)
//     are ER; "aI2" is AY; "w#" (the wh of "somewhere") is W; Caribbean "t[" (dental t for th,
//     "thing") is TH.
//   * foreign sounds eSpeak keeps for a few loanwords: "x" (the ch of "Bach") -> K as CMUdict
//     does; nasal vowels "A~", "O~" -> AA, AO; "o", "O" -> OW, AO.
struct Row {
  std::string_view mnemonic;
  std::array<std::string_view, 2> phones;
};

constexpr std::array kTable = {
    // Vowels and diphthongs.
    Row{"a", {"AE", ""}},
    Row{"aa", {"AE", ""}},
    Row{"a#", {"AH", ""}},
    Row{"A:", {"AA", ""}},
    Row{"A@", {"AA", "R"}},
    Row{"A~", {"AA", ""}},
    Row{"0", {"AA", ""}},
    Row{"O", {"AO", ""}},
    Row{"O:", {"AO", ""}},
    Row{"O2", {"AO", ""}},
    Row{"O@", {"AO", "R"}},
    Row{"O~", {"AO", ""}},
    Row{"o", {"OW", ""}},
    Row{"o@", {"AO", "R"}},
    Row{"oU", {"OW", ""}},
    Row{"OI", {"OY", ""}},
    Row{"E", {"EH", ""}},
    Row{"e@", {"EH", "R"}},
    Row{"eI", {"EY", ""}},
    Row{"I", {"IH", ""}},
    Row{"I#", {"IH", ""}},
    Row{"I2", {"IH", ""}},
    Row{"i", {"IY", ""}},
    Row{"i:", {"IY", ""}},
    Row{"i@", {"IY", "AH"}},
    Row{"i@3", {"IH", "R"}},
    Row{"U", {"UH", ""}},
    Row{"U@", {"UH", "R"}},
    Row{"u:", {"UW", ""}},
    Row{"V", {"AH", ""}},
    Row{"@", {"AH", ""}},
    Row{"@2", {"AH", ""}},
    Row{"@-", {"AH", ""}},
    Row{"3", {"ER", ""}},
    Row{"3:", {"ER", ""}},
    Row{"aI", {"AY", ""}},
    Row{"aI@", {"AY", "AH"}},
    Row{"aI3", {"AY", "ER"}},
    Row{"aI2", {"AY", ""}},
    Row{"aU", {"AW", ""}},
    Row{"IR", {"ER", ""}},
    Row{"VR", {"ER", ""}},
    // Syllabic consonants.
    Row{"@L", {"AH", "L"}},
    Row{"n-", {"AH", "N"}},
    // Consonants.
    Row{"p", {"P", ""}},
    Row{"b", {"B", ""}},
    Row{"t", {"T", ""}},
    Row{"t#", {"T", ""}},
    Row{"t2", {"T", ""}},
    Row{"?", {"T", ""}},
    Row{"d", {"D", ""}},
    Row{"k", {"K", ""}},
    Row{"x", {"K", ""}},
    Row{"g", {"G", ""}},
    Row{"tS", {"CH", ""}},
    Row{"dZ", {"JH", ""}},
    Row{"f", {"F", ""}},
    Row{"v", {"V", ""}},
    Row{"T", {"TH", ""}},
    Row{"D", {"DH", ""}},
    Row{"s", {"S", ""}},
    Row{"z", {"Z", ""}},
    Row{"S", {"SH", ""}},
    Row{"Z", {"ZH", ""}},
    Row{"h", {"HH", ""}},
    Row{"m", {"M", ""}},
    Row{"n", {"N", ""}},
    Row{"N", {"NG", ""}},
    Row{"l", {"L", ""}},
    Row{"l#", {"L", ""}},
    Row{"r", {"R", ""}},
    Row{"r-", {"R", ""}},
    Row{"w", {"W", ""}},
    Row{"w#", {"W", ""}},
    Row{"j", {"Y", ""}},
    Row{"t[", {"TH", ""}},
    // A modifier: the palatal glide eSpeak puts between two vowels ("api" p i: ; aI). CMUdict
    // has no phone for it; its time belongs to the vowel before.
    Row{";", {"", ""}},
};

struct MappedRow {
  std::string_view mnemonic;
  std::array<phonetics::PhoneId, 2> phones;
  std::size_t count;
};

std::array<MappedRow, kTable.size()> build_mapped_table() {
  std::array<MappedRow, kTable.size()> mapped{};
  for (std::size_t i = 0; i < kTable.size(); ++i) {
    mapped[i].mnemonic = kTable[i].mnemonic;
    for (const auto name : kTable[i].phones) {
      if (!name.empty()) mapped[i].phones[mapped[i].count++] = phonetics::parse_phone(name);
    }
  }
  return mapped;
}

const std::array<MappedRow, kTable.size()>& mapped_table() {
  static const auto table = build_mapped_table();
  return table;
}

constexpr phonetics::PhoneId kSilencePhones[] = {phonetics::kSilence};

struct Articulated {
  std::vector<phonetics::PhoneId> phones;
  bool understood = true;
};

// Phones worked out once for each mnemonic, each set of available phones and each face's
// articulations. std::map's nodes stay put, so the spans handed out stay valid as it grows.
template <typename Work>
const Articulated& cached(std::string_view kind, std::string_view mnemonic,
                          const std::array<bool, phonetics::kPhoneCount>& available,
                          const phonetics::PhoneArticulations& face, Work work) {
  static_assert(phonetics::kPhoneCount <= 64);
  std::uint64_t mask = 0;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) mask |= available[p] ? std::uint64_t{1} << p : 0;
  // The face's articulations as text (exact: the doubles' bytes): equal tables, one entry.
  std::string key_text;
  for (const phonetics::Articulation& a : face) {
    for (const double value : {a.place, a.stricture, a.openness, a.rounding})
      key_text.append(reinterpret_cast<const char*>(&value), sizeof value);
    for (const bool flag : {a.voiced, a.nasal, a.lateral, a.rhotic, a.silent}) key_text += flag ? '1' : '0';
  }
  key_text += kind;
  key_text += '\0';
  key_text += mnemonic;
  static std::mutex mutex;
  static std::map<std::pair<std::uint64_t, std::string>, Articulated, std::less<>> cache;
  const std::lock_guard lock(mutex);
  auto key = std::pair{mask, std::move(key_text)};
  if (const auto found = cache.find(key); found != cache.end()) return found->second;
  return cache.emplace(std::move(key), work()).first->second;
}

// A mnemonic by its articulation.
const Articulated& articulated(std::string_view mnemonic, const std::array<bool, phonetics::kPhoneCount>& available,
                               const phonetics::PhoneArticulations& face) {
  return cached("notation", mnemonic, available, face, [&] {
    const MnemonicSounds sounds = mnemonic_sounds(mnemonic);
    return Articulated{phonetics::nearest_phones(sounds.sounds, available, face), sounds.not_understood.empty()};
  });
}

// An English row's phones on the speaker's face: each consonant the nearest of the available
// consonants as `face` has them (of K and G, the one this face shows as a velar stop), each
// vowel kept. A consonant's mouth in the speaker's recordings is mostly its neighbours' (the jaw
// and lips of the vowels around it), a vowel's its own target.
const Articulated& english_on_face(const MappedRow& row, const std::array<bool, phonetics::kPhoneCount>& available,
                                   const phonetics::PhoneArticulations& face) {
  return cached("english", row.mnemonic, available, face, [&] {
    std::array<bool, phonetics::kPhoneCount> consonants{};
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
      consonants[p] =
          available[p] && phonetics::is_consonant(phonetics::articulation(static_cast<phonetics::PhoneId>(p)));
    Articulated entry;
    for (std::size_t i = 0; i < row.count; ++i) {
      const phonetics::PhoneId phone = row.phones[i];
      const auto nearest = phonetics::is_consonant(phonetics::articulation(phone))
                               ? phonetics::nearest_phone(phonetics::articulation(phone), consonants, face)
                               : std::nullopt;
      entry.phones.push_back(nearest.value_or(phone));
    }
    return entry;
  });
}

const MappedRow* english_row(std::string_view mnemonic) {
  const auto& table = mapped_table();
  const auto row = std::find_if(table.begin(), table.end(), [&](const MappedRow& r) { return r.mnemonic == mnemonic; });
  return row == table.end() ? nullptr : &*row;
}

}  // namespace

std::string voice_language(std::string_view voice) {
  voice = voice.substr(0, voice.find('+'));
  if (const auto slash = voice.rfind('/'); slash != std::string_view::npos) voice.remove_prefix(slash + 1);
  return to_lower(voice);
}

bool is_english(std::string_view language) {
  const std::string lower = to_lower(language);
  return lower == "en" || lower.starts_with("en-");
}

std::span<const LanguageSound> language_sounds() {
  // eSpeak writes the close central vowel ɨ of Polish "y", Russian "ы" and European Portuguese's
  // reduced e as "y", the notation's front rounded vowel (French "u"); the face tells them apart.
  // Italian and Portuguese write a tap in a cluster with a short schwa beside it ("t@-*" in
  // "treno", "a*@-v" in "árvores"): the tap's own vocalic release, not a vowel the jaw makes.
  static constexpr std::array kSounds = {
      LanguageSound{"pl", "y", "i\""}, LanguageSound{"pt", "y", "i\""}, LanguageSound{"ru", "y", "i\""},
      LanguageSound{"it", "@-", "*"},  LanguageSound{"pt", "@-", "*"},
  };
  return kSounds;
}

EspeakPhones espeak_phones(std::string_view mnemonic, std::string_view language,
                           const std::array<bool, phonetics::kPhoneCount>& available,
                           const phonetics::PhoneArticulations& face) {
  // Every pause eSpeak inserts starts with '_' ("_" short, "_:" clause, "_!", "_|" …) but "||";
  // "_j" (Japanese's palatal glide) is a sound.
  const bool named_sound = mnemonic.size() > 1 && mnemonic[1] >= 'a' && mnemonic[1] <= 'z';
  if ((mnemonic.starts_with('_') && !named_sound) || mnemonic.starts_with('|')) return {kSilencePhones};
  // "(fr)": eSpeak switches language for the words that follow; no sound of its own.
  if (mnemonic.starts_with('(')) return {};
  const bool english = is_english(language);
  if (english) {
    if (const MappedRow* row = english_row(mnemonic)) {
      if (face == phonetics::phone_articulations()) return {{row->phones.data(), row->count}};
      return {english_on_face(*row, available, face).phones};
    }
  }
  const std::string family = to_lower(language.substr(0, language.find('-')));
  std::string_view notation = mnemonic;
  for (const LanguageSound& sound : language_sounds())
    if (sound.language == family && sound.mnemonic == mnemonic) notation = sound.notation;
  const Articulated& entry = articulated(notation, available, face);
  return {entry.phones, english || !entry.understood};
}

std::vector<std::string_view> known_espeak_phonemes() {
  std::vector<std::string_view> names;
  for (const auto& row : kTable) names.push_back(row.mnemonic);
  names.push_back("_");
  names.push_back("_:");
  return names;
}

bool absorbed_after(phonetics::PhoneId previous, phonetics::PhoneId phone) {
  static const phonetics::PhoneId r = phonetics::parse_phone("R");
  static const phonetics::PhoneId er = phonetics::parse_phone("ER");
  return phone == r && (previous == r || previous == er);
}

}  // namespace lipmotion::synth
