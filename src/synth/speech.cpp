#include "synth/speech.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <vector>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "synth/espeak_library.hpp"
#include "synth/espeak_phones.hpp"
#include "synth/event_aligner.hpp"

namespace lipmotion::synth {
namespace {

// eSpeak NG keeps all its state in globals: every call below runs under this lock.
std::mutex engine_mutex;

// The synthesis in progress, for the C callback (set and cleared under engine_mutex).
struct Session {
  EventAligner* aligner = nullptr;
  SpeechSink* sink = nullptr;
  std::int64_t samples = 0;
  int sample_rate = 0;
  double max_duration = 0;                        // seconds: the speech stops with an Error beyond them
  const std::filesystem::path* source = nullptr;  // where the text came from, for that Error
  std::exception_ptr error;
};
Session* current_session = nullptr;

std::string status_message(espeak_ng_STATUS status) {
  char buffer[512] = {};
  espeak_library().ng_GetStatusCodeMessage(status, buffer, sizeof buffer);
  return buffer;
}

int on_synthesis(short* wav, int count, espeak_EVENT* events) {
  Session& session = *current_session;
  try {
    // The events of a call fall inside the samples it delivers: audio first, then the phones
    // those samples complete.
    if (wav != nullptr && count > 0) {
      const std::span<const std::int16_t> samples(reinterpret_cast<const std::int16_t*>(wav),
                                                  static_cast<std::size_t>(count));
      session.aligner->audio(samples);
      session.sink->audio(samples);
      session.samples += count;
      if (double(session.samples) > session.max_duration * session.sample_rate)
        throw Error(fmt::format("its speech lasts longer than the {:g} s allowed (--max-duration raises the limit)",
                                session.max_duration),
                    *session.source);
    }
    for (const espeak_EVENT* event = events; event != nullptr && event->type != espeakEVENT_LIST_TERMINATED; ++event) {
      if (event->type == espeakEVENT_WORD) {
        session.aligner->word(static_cast<std::size_t>(event->text_position), static_cast<std::size_t>(event->length));
      } else if (event->type == espeakEVENT_PHONEME) {
        // The mnemonic fills up to 8 bytes, zero-terminated only when shorter.
        char name[sizeof event->id.string + 1] = {};
        std::memcpy(name, event->id.string, sizeof event->id.string);
        // `sample` is the event's exact output sample (audio_position is the same in whole ms).
        const auto final_phones = session.aligner->phoneme(name, event->sample);
        if (!final_phones.empty()) session.sink->phones(final_phones);
      }
    }
  } catch (...) {
    session.error = std::current_exception();
    return 1;  // abort the synthesis
  }
  return 0;
}

// Loads eSpeak's data once; returns its sample rate.
int initialize_engine() {
  static int sample_rate = 0;
  if (sample_rate > 0) return sample_rate;
  // Where eSpeak looks: $ESPEAK_DATA_PATH, ~/espeak-ng-data, then its built-in folder
  // (/usr/lib/x86_64-linux-gnu/espeak-ng-data on Debian, package espeak-ng-data).
  const char* env = std::getenv("ESPEAK_DATA_PATH");
  const std::filesystem::path where =
      env != nullptr ? std::filesystem::path(env) : std::filesystem::path("espeak-ng-data");
  // A first initialisation that reports failure instead of printing it and exiting, as
  // espeak_Initialize would...
  espeak_library().ng_InitializePath(nullptr);
  espeak_ng_ERROR_CONTEXT context = nullptr;
  const espeak_ng_STATUS status = espeak_library().ng_Initialize(&context);
  espeak_library().ng_ClearErrorContext(&context);
  if (status != ENS_OK) {
    throw Error("eSpeak NG's data could not be loaded (" + status_message(status) +
                    "): install the espeak-ng-data package or set ESPEAK_DATA_PATH to the folder that holds it",
                where);
  }
  // ...then the one call that can turn phoneme events on (espeak_ng_* has no way to).
  const int rate = espeak_library().Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                                               espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
  if (rate <= 0) throw Error("eSpeak NG failed to start its synchronous output", where);
  espeak_library().SetSynthCallback(on_synthesis);
  sample_rate = rate;
  return sample_rate;
}

// By voice name or file ("en-us", "en-us+f3"), else by language ("en-gb" is the voice file
// gmw/en), as the espeak-ng command's -v does.
// (By language eSpeak takes the nearest one, so the language must be one a voice names.)
bool some_voice_speaks(const std::string& language) {
  const std::string wanted = to_lower(language);
  for (const espeak_VOICE* const* voice = espeak_library().ListVoices(nullptr); voice != nullptr && *voice != nullptr;
       ++voice) {
    // `languages`: entries of one priority byte and a zero-terminated name, then a zero byte.
    for (const char* entry = (*voice)->languages; entry != nullptr && *entry != 0;) {
      const std::string name(entry + 1);
      if (to_lower(name) == wanted) return true;
      entry += 1 + name.size() + 1;
    }
  }
  return false;
}

// Whether `voice` ("NAME" or "NAME+VARIANT") names voices eSpeak NG lists: by a voice's name, file
// or language, and a variant's file. Only such names reach eSpeak, whose voice selection copies
// the name into a fixed buffer.
bool is_listed_voice(const std::string& voice) {
  const std::size_t plus = voice.find('+');
  const std::string base = to_lower(voice.substr(0, plus));
  const auto names_voice = [&](const espeak_VOICE& listed) {
    if (listed.name != nullptr && to_lower(listed.name) == base) return true;
    if (listed.identifier != nullptr && to_lower(listed.identifier) == base) return true;
    return false;
  };
  bool base_found = some_voice_speaks(base);
  for (const espeak_VOICE* const* v = espeak_library().ListVoices(nullptr);
       !base_found && v != nullptr && *v != nullptr; ++v)
    base_found = names_voice(**v);
  if (!base_found || plus == std::string::npos) return base_found;
  const std::string variant = to_lower(voice.substr(plus + 1));
  espeak_VOICE variants{};
  variants.languages = "variant";
  for (const espeak_VOICE* const* v = espeak_library().ListVoices(&variants); v != nullptr && *v != nullptr; ++v) {
    const std::string file = (*v)->identifier != nullptr ? to_lower((*v)->identifier) : std::string();
    if (file == "!v/" + variant || ((*v)->name != nullptr && to_lower((*v)->name) == variant)) return true;
  }
  return false;
}

espeak_ng_STATUS select_voice(const std::string& voice) {
  if (!is_listed_voice(voice)) return ENS_VOICE_NOT_FOUND;
  if (espeak_library().ng_SetVoiceByName(voice.c_str()) == ENS_OK) return ENS_OK;
  if (!some_voice_speaks(voice)) return ENS_VOICE_NOT_FOUND;
  espeak_VOICE properties{};
  properties.languages = voice.c_str();
  return espeak_library().ng_SetVoiceByProperties(&properties);
}

bool is_blank_text(std::string_view text) { return trim(text).empty(); }

class SpeechCollector final : public SpeechSink {
 public:
  explicit SpeechCollector(Speech& speech) : speech_(speech) {}
  void start(int sample_rate) override { speech_.sample_rate = sample_rate; }
  void audio(std::span<const std::int16_t> samples) override {
    speech_.samples.insert(speech_.samples.end(), samples.begin(), samples.end());
  }
  void phones(std::span<const phonetics::PhoneInterval>) override {}

 private:
  Speech& speech_;
};

}  // namespace

void SpeechOptions::validate() const {
  if (rate < kMinimumRate || rate > kMaximumRate) {
    throw UsageError("--rate " + std::to_string(rate) + " is outside eSpeak NG's range of " +
                     std::to_string(kMinimumRate) + " to " + std::to_string(kMaximumRate) + " words per minute");
  }
  check_max_duration_option(max_duration);
}

phonetics::Alignment speak(std::string_view text, const SpeechOptions& options, SpeechSink& sink,
                           const std::filesystem::path& source) {
  options.validate();
  if (is_blank_text(text)) throw UsageError("no text to speak");
  const std::string text_copy(text);  // zero-terminated for eSpeak

  const std::lock_guard lock(engine_mutex);
  const int sample_rate = initialize_engine();
  if (const auto status = select_voice(options.voice); status != ENS_OK) {
    throw Error("eSpeak NG voice '" + shorten(options.voice) + "' not found (" + status_message(status) +
                "; `espeak-ng --voices=en` lists them)");
  }
  espeak_library().ng_SetParameter(espeakRATE, options.rate, 0);

  const std::string language = voice_language(options.voice);
  EventAligner aligner(text_copy, sample_rate, language, options.face_phones, options.face_articulations);
  Session session{&aligner, &sink, 0, sample_rate, options.max_duration, &source, nullptr};
  current_session = &session;
  sink.start(sample_rate);
  const espeak_ng_STATUS status = espeak_library().ng_Synthesize(text_copy.c_str(), text_copy.size() + 1, 0,
                                                                 POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, nullptr);
  current_session = nullptr;
  if (session.error) std::rethrow_exception(session.error);
  if (status != ENS_OK) throw Error("eSpeak NG failed to speak the text (" + status_message(status) + ")");

  if (const std::int64_t missing = aligner.last_event_sample() - session.samples; missing > 0) {
    const std::vector<std::int16_t> silence(static_cast<std::size_t>(missing), 0);
    sink.audio(silence);
    session.samples += missing;
  }
  const auto last_phones = aligner.finish(session.samples);
  if (!last_phones.empty()) sink.phones(last_phones);
  phonetics::Alignment alignment = aligner.take_alignment();
  if (alignment.words.empty()) throw Error("eSpeak NG spoke no words for the text '" + shorten(text_copy) + "'");
  if (!is_english(language)) {
    warn(
        "voice '{}' is not English: its phonemes become the nearest of the speaker's English phones by "
        "articulation (docs/PHONES.md), and the face was learnt on English speech",
        shorten(options.voice));
  }
  for (const std::string& fallback : aligner.fallbacks()) warn("{}", fallback);
  return alignment;
}

Speech synthesize(std::string_view text, const SpeechOptions& options, const std::filesystem::path& source) {
  Speech speech;
  SpeechCollector collector(speech);
  speech.alignment = speak(text, options, collector, source);
  return speech;
}

phonetics::Pronunciation guess_pronunciation(std::string_view word, const std::string& voice) {
  const std::string text(trim(word));
  if (text.empty()) throw UsageError("no word to pronounce");
  std::string phonemes;
  {
    const std::lock_guard lock(engine_mutex);
    initialize_engine();
    if (const auto status = select_voice(voice); status != ENS_OK)
      throw Error("eSpeak NG voice '" + shorten(voice) + "' not found (" + status_message(status) + ")");
    // eSpeak's ASCII mnemonics (bit 1 clear) with '_' between phonemes (bits 8-23); one call per
    // clause, which a single word is unless it holds punctuation.
    const void* cursor = text.c_str();
    while (cursor != nullptr) {
      const char* clause = espeak_library().TextToPhonemes(&cursor, espeakCHARS_UTF8, '_' << 8);
      if (clause != nullptr) phonemes += std::string(clause) + "_";
    }
  }
  std::replace(phonemes.begin(), phonemes.end(), ' ', '_');  // between the words of a clause
  phonetics::Pronunciation phones;
  for (std::string_view token : split(phonemes, '_')) {
    // Stress and syllable marks prefix a phoneme.
    while (!token.empty() && std::string_view("',%=").find(token.front()) != std::string_view::npos)
      token.remove_prefix(1);
    token = trim(token);
    if (token.empty()) continue;
    const auto [token_phones, fallback] = espeak_phones(token, voice_language(voice));
    if (fallback)
      warn("eSpeak NG phoneme '{}' in '{}' is not in the voice's table: spoken as its nearest by articulation", token,
           text);
    for (const phonetics::PhoneId phone : token_phones)
      if (phone != phonetics::kSilence && (phones.empty() || !absorbed_after(phones.back(), phone)))
        phones.push_back(phone);
  }
  if (phones.empty()) throw Error("eSpeak NG gives no phones for '" + text + "'");
  return phones;
}

}  // namespace lipmotion::synth
