// How a command generates a most likely path, bound the same way wherever one does (generate,
// stream, animate, evaluate).
#pragma once

#include <CLI/CLI.hpp>

#include "dynamics/model.hpp"

namespace lipmotion::cli {

// --plain: the paper's most likely path instead of the motion-filtered one with its residual
// process; --no-residual: the motion-filtered path alone; --live: the motion filter's live form.
// `generation` must outlive the parse.
inline void add_generation_option(CLI::App& app, dynamics::Generation& generation) {
  auto* plain = app.add_flag_function(
      "--plain", [&generation](std::int64_t) { generation = dynamics::Generation::plain; },
      "The paper's plain most likely path, without the motion filter and residual process the model learnt "
      "(docs/EVALUATION.md)");
  auto* no_residual = app.add_flag_function(
      "--no-residual", [&generation](std::int64_t) { generation = dynamics::Generation::smooth; },
      "The motion-filtered path without the residual process the model learnt (docs/DYNAMICS.md)");
  no_residual->excludes(plain);
  app.add_flag_function(
         "--live", [&generation](std::int64_t) { generation = dynamics::Generation::live; },
         "The motion filter run live, its future inputs replaced by the newest frame: no wait for them "
         "(docs/DYNAMICS.md)")
      ->excludes(plain)
      ->excludes(no_residual);
}

}  // namespace lipmotion::cli
