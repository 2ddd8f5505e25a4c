#include "synth/say.hpp"

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "phonetics/label_io.hpp"
#include "synth/wav_file.hpp"

namespace lipmotion::synth {

void SayOptions::validate() const {
  if (!text.empty() && !text_file.empty()) throw UsageError("give the text or --text-file, not both");
  if (text.empty() && text_file.empty()) throw UsageError("no text to speak (give TEXT or --text-file FILE)");
  if (output.empty()) throw UsageError("no output given (-o FILE.wav)");
  if (to_lower(output.extension().string()) != ".wav")
    throw UsageError("the speech is written as WAV: name the output *.wav", output);
  if (!alignment.empty()) {
    const auto format = phonetics::alignment_format_for(alignment);
    if (!format || !phonetics::can_write(*format))
      throw UsageError("unknown alignment format (expected .json, .lab or .TextGrid)", alignment);
    ensure_not_an_input(alignment, {output});
  }
  speech.validate();
}

std::string text_to_speak(const std::string& text, const std::filesystem::path& text_file) {
  if (text_file.empty()) return text;
  require_readable_file(text_file);
  return read_file(text_file);
}

SayReport say(const SayOptions& options) {
  options.validate();
  if (!options.text_file.empty()) {
    ensure_not_an_input(options.output, {options.text_file});
    if (!options.alignment.empty()) ensure_not_an_input(options.alignment, {options.text_file});
  }
  const std::string text = text_to_speak(options.text, options.text_file);
  Speech speech = synthesize(text, options.speech,
                             options.text_file.empty() ? std::filesystem::path("the text") : options.text_file);
  speech.alignment.audio = options.output.filename().string();

  // The WAV's temporary file first (an unwritable folder fails here, before anything exists),
  // then the alignment, then the WAV into place: a failure leaves neither file.
  AtomicOutput wav(options.output, /*binary=*/true);
  write_wav(wav.stream(), speech.samples, speech.sample_rate);
  if (!options.alignment.empty()) phonetics::write_alignment(options.alignment, speech.alignment);
  wav.commit();
  return {speech.alignment.duration, speech.alignment.words.size(), speech.alignment.phones.size()};
}

}  // namespace lipmotion::synth
