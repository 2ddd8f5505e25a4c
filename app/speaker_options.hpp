// The options of a speaker build, bound the same way on `speaker build` and `speaker plan`.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "dynamics/model.hpp"
#include "speaker/build.hpp"

namespace lipmotion::cli {

struct BuildOptionBinding {
  std::vector<std::string> models{"dpds"};
  std::size_t held_out = 0;
  CLI::Option* held_out_option = nullptr;
  std::vector<CLI::Option*> options;  // every option added
};

// Adds --transcripts, --models, --held-out, --annotate-frames, --no-preview and the aligner's options, writing into
// `options` and `binding`, which must outlive the parse.
inline void add_build_options(CLI::App& app, speaker::SpeakerBuildOptions& options, BuildOptionBinding& binding) {
  std::vector<std::string>& models = binding.models;
  binding.held_out_option =
      app.add_option("--held-out", binding.held_out,
                     "Clips held out to measure the speaker (default: a tenth, 1 to 20; none below 5 clips)");
  binding.options = {
      binding.held_out_option,
      app.add_option("--held-out-list", options.held_out_list, "Or hold out the clips this file names (one ID a line)"),
      app.add_option("--transcripts", options.transcripts,
                     "Folder searched for each clip's transcript (ID.txt, ID.align …)"),
      app.add_option("--models", models, "Dynamics models to train, comma-separated (dpds slds brand hmm arhmm)")
          ->delimiter(',')
          ->capture_default_str(),
      app.add_option("--annotate-frames", options.annotate_frames, "Frames in the face model's training sample")
          ->capture_default_str(),
      app.add_flag("!--no-preview", options.preview, "No report/preview.mp4"),
      app.add_option("--adapt-from", options.aligner_prior,
                     "Prior aligner the speaker's is adapted from (default: the shipped speaker's aligner_free.hmm, "
                     "else its aligner)"),
      app.add_flag("!--no-adapt", options.adapt, "Train the aligner from a flat start instead of adapting a prior's"),
      app.add_option(
          "--aligner-config", options.aligner_config,
          "With --no-adapt: HTK config file changing the aligner's MFCC analysis (as aligner train --config)"),
      app.add_flag("!--no-short-pause", options.short_pause,
                   "With --no-adapt: no sp between words in the aligner's training"),
  };
}

// After the parse: the model kinds and the held-out count into the options.
inline void complete_build_options(speaker::SpeakerBuildOptions& options, const BuildOptionBinding& binding) {
  options.models.clear();
  for (const std::string& name : binding.models) options.models.push_back(dynamics::parse_kind(name));
  if (binding.held_out_option->count() > 0) options.held_out = binding.held_out;
}

inline CLI::Option* add_jobs_option(CLI::App& app, unsigned& jobs) {
  return app.add_option("--jobs", jobs, "Threads for the work that is parallel (default: every core)");
}

inline void set_jobs(unsigned jobs) {
  if (jobs > 256) throw UsageError("--jobs must be at most 256");
  set_default_thread_count(jobs);
}

}  // namespace lipmotion::cli
