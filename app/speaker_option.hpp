// --speaker DIR and the model options beside it (--aligner, --aam, --model), bound the same way on
// every command that loads a model. After parsing, resolve() turns each into the file to load by
// the one resolver (core/speaker_locator.hpp): a file given stays; otherwise the speaker's.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/speaker_locator.hpp"

namespace lipmotion::cli {

// --speaker DIR into `speaker`, for a command whose library call resolves its models itself.
inline CLI::Option* add_speaker_option(CLI::App& app, std::filesystem::path& speaker) {
  return app.add_option("--speaker", speaker,
                        "Speaker folder whose models to use (default: $LIPMOTION_SPEAKER, else the installed default "
                        "speaker, else the source tree's models/grid_s1)");
}

class ModelOptions {
 public:
  static std::shared_ptr<ModelOptions> add_to(CLI::App& app) {
    auto options = std::shared_ptr<ModelOptions>(new ModelOptions);
    add_speaker_option(app, options->speaker_);
    return options;
  }

  // Adds the option `name` writing into `file` (which must outlive the parse).
  CLI::Option* add(CLI::App& app, const std::string& name, std::filesystem::path& file, SpeakerModel model,
                   const std::string& help) {
    models_.emplace_back(&file, model);
    return app.add_option(name, file, help + " (default: the speaker's)");
  }

  // Each model option left empty becomes the speaker's file; a dynamics model may be a kind name.
  void resolve() const {
    for (const auto& [file, model] : models_) *file = resolve_model(*file, speaker_, model);
  }

  const std::filesystem::path& speaker() const { return speaker_; }

 private:
  ModelOptions() = default;
  std::filesystem::path speaker_;
  std::vector<std::pair<std::filesystem::path*, SpeakerModel>> models_;
};

}  // namespace lipmotion::cli
