// The CLI's subcommands. Each lives in its own file under commands/ and registers itself here;
// a command only binds options to a library call: no algorithms in app/.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace lipmotion::cli {

using Runner = std::function<void()>;

struct Command {
  std::string name;     // "mfcc", or "aam track" for a command in a group
  std::string summary;  // one line for `lipmotion --help`
  int order = 0;        // position in --help: the pipeline's order
  // Adds the command's options to its CLI11 subcommand and returns what runs it.
  std::function<Runner(CLI::App&)> setup;
};

// Called from a static initialiser in each command's file.
bool register_command(Command command);
std::vector<Command>& registered_commands();

}  // namespace lipmotion::cli
