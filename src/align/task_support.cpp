#include "align/task_support.hpp"

#include <fmt/format.h>

#include "align/features.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/speaker_locator.hpp"
#include "core/text.hpp"
#include "phonetics/label_io.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;

phonetics::Lexicon load_lexicon(const std::vector<fs::path>& extra) {
  phonetics::Lexicon lexicon = phonetics::Lexicon::load();
  for (const fs::path& file : extra) lexicon.add_file(file);
  return lexicon;
}

std::vector<WordPronunciations> pronounce_words(const phonetics::Lexicon& lexicon,
                                                const std::vector<std::string>& words) {
  std::vector<WordPronunciations> out;
  for (const std::vector<phonetics::Pronunciation>& variants : phonetics::pronounce(lexicon, words))
    out.emplace_back(variants.begin(), variants.end());
  return out;
}

std::vector<WordPronunciations> PronunciationSource::pronounce(const std::vector<std::string>& words) {
  if (options_.lexicons.empty()) {
    std::vector<WordPronunciations> out;
    for (const std::string& word : words) {
      const auto it = model_.pronunciations.find(to_lower(word));
      if (it == model_.pronunciations.end()) break;
      out.push_back(it->second);
    }
    if (out.size() == words.size()) return out;
  }
  std::call_once(loaded_, [&] { lexicon_ = load_lexicon(options_.lexicons); });
  {
    const std::shared_lock reading(guessing_);
    if (!options_.guess || phonetics::unknown_words(lexicon_, words).empty()) return pronounce_words(lexicon_, words);
  }
  const std::unique_lock adding(guessing_);
  phonetics::add_guesses(lexicon_, words, options_.guess);
  return pronounce_words(lexicon_, words);
}

LoadedModel load_model(const fs::path& path) {
  LoadedModel loaded{AcousticModel::load(path), {}};
  try {
    loaded.features = parse_htk_config(loaded.model.feature_config);
  } catch (const Error&) {
    std::throw_with_nested(Error("invalid aligner model: bad feature configuration", path));
  }
  if (loaded.features.dimension() != loaded.model.dim())
    throw Error("invalid aligner model: its feature configuration does not give its dimensions", path);
  return loaded;
}

fs::path default_aligner_path() { return resolve_model({}, {}, SpeakerModel::aligner); }

fs::path model_or_default(const fs::path& model) { return model.empty() ? default_aligner_path() : model; }

AlignedSpeech align_media(const Aligner& aligner, const audio::MfccOptions& features, const fs::path& media,
                          const std::vector<std::string>& words, const std::vector<WordPronunciations>& pronunciations,
                          const AlignOptions& options) {
  const Utterance utterance = load_utterance(media, features);
  AlignedSpeech result;
  try {
    result.alignment = aligner.align(utterance, words, pronunciations, options, &result.checks);
  } catch (const Error&) {
    std::throw_with_nested(Error("cannot align", media));
  }
  result.alignment.audio = media.filename().string();
  return result;
}

void check_output(const fs::path& output, std::initializer_list<fs::path> inputs) {
  if (output.empty()) throw UsageError("no output file given (-o)");
  ensure_not_an_input(output, inputs);
  const auto format = phonetics::alignment_format_for(output);
  if (!format || !phonetics::can_write(*format)) throw UsageError("output must be .json, .lab or .TextGrid", output);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::vector<phonetics::PhoneId> speech_phones(const phonetics::Alignment& a) {
  std::vector<phonetics::PhoneId> phones;
  for (const phonetics::PhoneInterval& p : a.phones)
    if (p.phone != phonetics::kSilence) phones.push_back(p.phone);
  return phones;
}

}  // namespace lipmotion::align
