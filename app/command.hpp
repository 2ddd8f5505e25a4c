// The CLI's subcommands. The table in command.cpp names them all, in the order `lipmotion --help`
// lists them, with their one-line summaries; each lives in its own file under commands/ and
// registers its setup under its name. A command only binds options to a library call: no
// algorithms in app/.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace lipmotion::cli {

using Runner = std::function<void()>;
// Adds the command's options to its CLI11 subcommand and returns what runs it.
using Setup = std::function<Runner(CLI::App&)>;

struct Command {
  std::string name;     // "mfcc", or "aam track" for a command in a group
  std::string summary;  // one line for `lipmotion --help`
  Setup setup;          // empty until the command's file registers it
};

// Called from a static initialiser in each command's file. A name the table lacks stops the
// program at start-up (so that every CLI test catches it).
bool register_command(const std::string& name, Setup setup);
// Every command of the table, in its order.
const std::vector<Command>& registered_commands();

}  // namespace lipmotion::cli
