// What the aligner's tasks (tasks.hpp) share, inside the library: pronunciations for a loaded
// model, one clip aligned by a loaded aligner, the checks of an alignment output.
#pragma once

#include <chrono>
#include <filesystem>
#include <initializer_list>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <vector>

#include "align/tasks.hpp"

namespace lipmotion::align {

// CMUdict with the `extra` lexicons over it.
phonetics::Lexicon load_lexicon(const std::vector<std::filesystem::path>& extra);

std::vector<WordPronunciations> pronounce_words(const phonetics::Lexicon& lexicon,
                                                const std::vector<std::string>& words);

// Pronunciations from the model's own lexicon when it knows every word and the user gave no
// --lexicon; otherwise from CMUdict and the --lexicon files, loaded once on first need (reading
// all of CMUdict costs more than aligning a short clip), and the guesser's for words none has.
// Safe to call from several threads.
class PronunciationSource {
 public:
  PronunciationSource(const AcousticModel& model, PronunciationOptions options)
      : model_(model), options_(std::move(options)) {}

  std::vector<WordPronunciations> pronounce(const std::vector<std::string>& words);

 private:
  const AcousticModel& model_;
  PronunciationOptions options_;
  std::once_flag loaded_;
  std::shared_mutex guessing_;  // guesses are added to lexicon_ while other threads read it
  phonetics::Lexicon lexicon_;
};

// `model`, or the default speaker's aligner when empty.
std::filesystem::path model_or_default(const std::filesystem::path& model);

// One media file aligned to its words by a loaded aligner, as `align` does for one clip and for
// each clip of a corpus. Error naming the media when the aligner refuses it.
AlignedSpeech align_media(const Aligner& aligner, const audio::MfccOptions& features,
                          const std::filesystem::path& media, const std::vector<std::string>& words,
                          const std::vector<WordPronunciations>& pronunciations, const AlignOptions& options);

// UsageError unless `output` is given, is none of `inputs` and names a writable alignment format.
void check_output(const std::filesystem::path& output, std::initializer_list<std::filesystem::path> inputs);

double seconds_since(std::chrono::steady_clock::time_point start);

// The alignment's phones without its silences.
std::vector<phonetics::PhoneId> speech_phones(const phonetics::Alignment& a);

}  // namespace lipmotion::align
