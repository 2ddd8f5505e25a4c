// lipmotion survey serve survey.json --db responses.sqlite [--host H] [--port N] [--timeout S]
// [--max-connections N]: the forced-choice test on the web, answers into SQLite, until Ctrl-C or
// SIGTERM.
#include <iostream>
#include <memory>

#include "command.hpp"
#include "core/log.hpp"
#include "survey/server.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<survey::ServeOptions>();
  app.footer(
      "Participants open the printed URL: instructions, then their pairs one page at a time (two videos side by\n"
      "side, 'left is real', 'cannot decide', 'right is real'). Videos and pages name no method. Each answer is\n"
      "committed to the database at once (SQLite, WAL); a restarted server resumes every session. Stop with\n"
      "Ctrl-C or SIGTERM. Analyse with: lipmotion survey analyse responses.sqlite -o report/");
  app.add_option("test", options->test, "The test file from survey prepare (survey.json, or its folder)")->required();
  app.add_option("--db", options->database, "Response database (SQLite; created when missing)")->required();
  app.add_option("--host", options->host, "Address to listen on (0.0.0.0: every interface)")->capture_default_str();
  app.add_option("--port", options->port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--timeout", options->timeout_seconds,
                 "Seconds a request may take to arrive whole, and a connection may stay silent")
      ->capture_default_str();
  app.add_option("--max-connections", options->max_connections, "Connections open at once; requests beyond get 503")
      ->capture_default_str();
  return [options]() {
    // The URL is the command's result (with --port 0 the only way to learn the port): it prints
    // even with --quiet.
    survey::serve(*options, [&](const std::string& url) {
      std::cout << "lipmotion survey: serving the test at " << url << " (responses in " << options->database.string()
                << "); Ctrl-C stops" << std::endl;
    });
    summarise("lipmotion survey: stopped");
  };
}

const bool registered = register_command("survey serve", setup);

}  // namespace
}  // namespace lipmotion::cli
