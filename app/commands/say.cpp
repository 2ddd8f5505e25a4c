// lipmotion say "TEXT" -o speech.wav [--alignment A.json|.lab|.TextGrid]: eSpeak NG speaks the
// text; its own phoneme events are the alignment.
#include <memory>

#include "command.hpp"
#include "core/log.hpp"
#include "max_duration_option.hpp"
#include "synth/say.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<synth::SayOptions>();
  app.add_option("text", options->text,
                 "What to say (in the voice's language; numbers and abbreviations are read as eSpeak NG reads them)");
  app.add_option("--text-file", options->text_file, "Read the text from this UTF-8 file instead");
  app.add_option("-o,--output", options->output, "The speech: 16-bit mono WAV at 22050 Hz")->required();
  app.add_option("--alignment", options->alignment,
                 "Also write the words' and phones' times (.json, .lab or .TextGrid: docs/FORMATS.md, \"Alignments\")");
  app.add_option(
         "--voice", options->speech.voice,
         "eSpeak NG voice (en-us, en-gb, en-us+f3; fr, de, es … with a warning: the face was learnt on English)")
      ->capture_default_str();
  app.add_option("--rate", options->speech.rate, "Speaking rate in words per minute (80 to 450)")
      ->capture_default_str();
  add_max_duration_option(app, options->speech.max_duration);
  return [options]() {
    const synth::SayReport report = synth::say(*options);
    info("{}: {:.2f} s, {} words, {} phones", options->output.string(), report.duration, report.words, report.phones);
  };
}

const bool registered = register_command("say", setup);

}  // namespace
}  // namespace lipmotion::cli
