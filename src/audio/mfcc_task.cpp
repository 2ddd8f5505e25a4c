#include "audio/mfcc_task.hpp"

#include <set>

#include "audio/feature_csv.hpp"
#include "audio/htk_file.hpp"
#include "audio/mfcc.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion::audio {
namespace fs = std::filesystem;

namespace {

enum class OutputFormat { htk, csv };

OutputFormat format_of(const fs::path& output) {
  const std::string extension = to_lower(output.extension().string());
  if (extension == ".mfc" || extension == ".htk") return OutputFormat::htk;
  if (extension == ".csv") return OutputFormat::csv;
  throw UsageError(
      "unknown output format '" + output.extension().string() + "': use .mfc or .htk (HTK parameter file) or .csv",
      output);
}

void write_features(const fs::path& input, const fs::path& output, const MfccOptions& options, unsigned threads) {
  const media::AudioClip clip = media::decode_audio(input, options.sample_rate);
  FeatureMatrix features;
  try {
    features = compute_mfcc(clip, options, threads);
  } catch (const Error& e) {
    throw Error(e.what(), input);
  }
  if (format_of(output) == OutputFormat::htk) {
    write_htk_parameters(output,
                         HtkParameters{options.target_kind, static_cast<std::int32_t>(std::lround(options.target_rate)),
                                       std::move(features)});
  } else {
    write_feature_csv(output, features, mfcc_column_names(options), options.target_rate * 1e-7);
  }
}

}  // namespace

fs::path MfccTaskOptions::output_for(std::size_t index) const {
  if (inputs.size() == 1) return output;
  return output / inputs[index].stem().replace_extension(format);
}

void MfccTaskOptions::validate() const {
  if (inputs.empty()) throw UsageError("no audio input given");
  if (output.empty()) throw UsageError("no output given (-o)");
  if (inputs.size() > 1) {
    if (format != "mfc" && format != "htk" && format != "csv") {
      throw UsageError("--format must be mfc, htk or csv, not '" + shorten(format) + "'");
    }
    std::error_code ec;
    if (fs::exists(output, ec) && !fs::is_directory(output, ec)) {
      throw UsageError("with several inputs the output must be a folder", output);
    }
    std::set<fs::path> stems;
    for (const fs::path& input : inputs) {
      if (!stems.insert(input.stem()).second) {
        throw UsageError("two inputs share the name " + input.stem().string() + ", so their outputs would collide",
                         input);
      }
    }
  }
  std::vector<fs::path> read = inputs;
  if (!config.empty()) read.push_back(config);
  if (inputs.size() == 1) {
    format_of(output);
    ensure_not_an_input(output, read);
    return;
  }
  // Many outputs against many inputs: compare canonical paths through a set, not pair by pair.
  std::set<fs::path> read_paths;
  std::error_code ec;
  for (const fs::path& path : read) read_paths.insert(fs::weakly_canonical(path, ec));
  format_of(output_for(0));
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const fs::path target = output_for(i);
    if (read_paths.contains(fs::weakly_canonical(target, ec)))
      throw UsageError("output would overwrite an input", target);
  }
}

MfccOptions resolve_mfcc_options(const MfccTaskOptions& task) {
  MfccOptions options;
  if (!task.config.empty()) read_htk_config(task.config, options);
  for (const auto& [name, value] : task.variables) {
    if (!options.set(name, value)) throw UsageError("unknown HTK variable " + name);
  }
  if (task.sample_rate) options.sample_rate = *task.sample_rate;
  options.validate();
  return options;
}

void run_mfcc_task(const MfccTaskOptions& task) {
  task.validate();
  const MfccOptions options = resolve_mfcc_options(task);
  if (task.inputs.size() == 1) {
    write_features(task.inputs[0], task.output, options, 0);
    return;
  }
  ensure_directory(task.output);
  Progress progress("mfcc", task.inputs.size());
  parallel_for(task.inputs.size(), [&](std::size_t i) {
    write_features(task.inputs[i], task.output_for(i), options, 1);
    progress.advance();
  });
}

}  // namespace lipmotion::audio
