// lipmotion mfcc AUDIO... -o OUT [--config FILE] [--sample-rate N] [--kind KIND] [--NAME VALUE ...]:
// HTK MFCC of media files (docs/FORMATS.md, "MFCC features"); HTK variables by their own names.
#include <memory>
#include <string>
#include <vector>

#include "audio/mfcc_task.hpp"
#include "command.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<audio::MfccTaskOptions>();
  auto sample_rate = std::make_shared<int>(16000);
  auto kind = std::make_shared<std::string>();
  app.add_option("audio", task->inputs, "Media files with sound (wav, flac, mp3, mpg, mp4 … anything FFmpeg reads)")
      ->required();
  app.add_option("-o,--output", task->output,
                 "Output file: .mfc or .htk (HTK parameter file) or .csv; with several inputs, a folder")
      ->required();
  app.add_option("--format", task->format, "File type written into the output folder for several inputs: mfc, htk, csv")
      ->capture_default_str();
  app.add_option("--config", task->config, "HTK config file (NAME = VALUE lines), applied before the options below");
  auto* rate_option = app.add_option("--sample-rate", *sample_rate,
                                     "Analysis rate in Hz; the audio is resampled to it (default 16000)");
  auto* kind_option =
      app.add_option("--kind", *kind, "TARGETKIND, e.g. MFCC_0, MFCC_E_D_A, MFCC_0_D_A_Z (default MFCC_0)");

  // One option per HTK variable, by its HTK name (--NUMCHANS 24); given ones are applied in order.
  struct Variable {
    std::string name;
    std::string value;
    CLI::Option* option;
  };
  auto variables = std::make_shared<std::vector<Variable>>();
  variables->reserve(audio::htk_variables().size());
  for (const audio::HtkVariable& variable : audio::htk_variables()) {
    variables->push_back({std::string(variable.name), {}, nullptr});
    Variable& bound = variables->back();
    bound.option = app.add_option("--" + bound.name, bound.value, std::string(variable.help))->group("HTK variables");
  }

  return [task, sample_rate, kind, rate_option, kind_option, variables]() {
    if (rate_option->count() > 0) task->sample_rate = *sample_rate;
    if (kind_option->count() > 0) task->variables.emplace_back("TARGETKIND", *kind);
    for (const Variable& variable : *variables) {
      if (variable.option->count() > 0) task->variables.emplace_back(variable.name, variable.value);
    }
    audio::run_mfcc_task(*task);
  };
}

const bool registered = register_command("mfcc", setup);

}  // namespace
}  // namespace lipmotion::cli
