// lipmotion: the command-line program. Builds the subcommand tree from the registry, parses,
// runs the chosen command, and turns any error into one line on stderr and an exit code
// (docs/CLI.md#exit-codes: 0 success, 1 runtime failure, 2 usage error).
#include <cstdio>
#include <map>
#include <new>
#include <string>

#include <CLI/CLI.hpp>

#include "command.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"

namespace {

int print_error(const std::string& message, int code) {
  std::fprintf(stderr, "lipmotion: error: %s\n", message.c_str());
  return code;
}

// Finds (or makes) the CLI11 subcommand for a possibly grouped name like "aam track".
CLI::App* subcommand_for(CLI::App& app, const std::string& name, std::map<std::string, CLI::App*>& groups,
                         const std::string& summary) {
  const auto space = name.find(' ');
  if (space == std::string::npos) return app.add_subcommand(name, summary);
  const std::string group = name.substr(0, space);
  CLI::App*& parent = groups[group];
  if (parent == nullptr) {
    parent = app.add_subcommand(group, group + " commands");
    parent->require_subcommand(1);
    parent->fallthrough();
  }
  return parent->add_subcommand(name.substr(space + 1), summary);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace lipmotion;
  CLI::App app{"lipmotion: learns how a person's face moves when they speak, and animates it for new speech.",
               "lipmotion"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", std::string(LIPMOTION_VERSION));
  bool quiet = false;
  bool verbose = false;
  app.add_flag("-q,--quiet", quiet, "Print only errors")->configurable(false);
  app.add_flag("-v,--verbose", verbose, "Print details of the work as it goes");
  std::string progress = "auto";
  app.add_option("--progress", progress,
                 "Progress of long work on stderr: auto (a bar on a terminal), json (one JSON line per update: "
                 "stage, done, total, seconds) or none")
      ->check(CLI::IsMember({"auto", "json", "none"}))
      ->capture_default_str();

  std::map<std::string, CLI::App*> groups;
  std::vector<std::pair<CLI::App*, cli::Runner>> runners;
  for (const cli::Command& command : cli::registered_commands()) {
    if (!command.setup) return print_error("internal error: no file registers the command '" + command.name + "'", 1);
    CLI::App* sub = subcommand_for(app, command.name, groups, command.summary);
    sub->fallthrough();
    runners.emplace_back(sub, command.setup(*sub));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return print_error(std::string(e.what()) + " (see lipmotion --help)", 2);
  }

  set_verbosity(quiet ? Verbosity::quiet : verbose ? Verbosity::verbose : Verbosity::normal);
  set_progress_format(progress == "json"   ? ProgressFormat::json
                      : progress == "none" ? ProgressFormat::none
                                           : ProgressFormat::automatic);
  try {
    for (const auto& [sub, run] : runners) {
      if (sub->parsed()) run();
    }
  } catch (const std::bad_alloc&) {
    return print_error("out of memory", 1);
  } catch (const std::exception& e) {
    // Messages name their inputs briefly; the cut guards against one that quotes a whole input.
    return print_error(shorten(describe(e), 2000), is_usage_error(e) ? 2 : 1);
  } catch (...) {
    return print_error("unexpected failure", 1);
  }
  return 0;
}
