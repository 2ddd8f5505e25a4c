// The work behind `lipmotion say`: options with their checks, and the call that speaks the text
// into a WAV file and, optionally, its alignment.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "synth/speech.hpp"

namespace lipmotion::synth {

struct SayOptions {
  std::string text;
  std::filesystem::path text_file;  // instead of `text`: a UTF-8 text file to speak
  std::filesystem::path output;     // OUT.wav
  std::filesystem::path alignment;  // optional .json, .lab or .TextGrid
  SpeechOptions speech;
  // UsageError: neither or both of text and text_file, output not .wav, an alignment format
  // that cannot be written, two outputs on one path, or bad speech options.
  void validate() const;
};

struct SayReport {
  double duration = 0.0;  // seconds of speech
  std::size_t words = 0;
  std::size_t phones = 0;
};

// The text (or the text file's) to `output`, and its alignment, each written atomically; when
// anything fails neither is left behind. Never writes over the text file.
SayReport say(const SayOptions& options);

// The text to speak: `text`, or the text file's contents (Error naming an unreadable file).
std::string text_to_speak(const std::string& text, const std::filesystem::path& text_file);

}  // namespace lipmotion::synth
