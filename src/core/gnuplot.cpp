#include "core/gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <cerrno>
#include <cstring>

#include "core/text.hpp"

extern char** environ;

namespace lipmotion {
namespace fs = std::filesystem;

std::string run_gnuplot(const fs::path& dir, const std::vector<std::string>& args) {
  const fs::path log = dir / ".gnuplot-messages.txt";
  std::vector<std::string> words = {"gnuplot"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned == ENOENT) throw GnuplotMissing("gnuplot is not installed (Debian: apt-get install gnuplot-nox)");
  if (spawned != 0) throw Error(std::string("cannot run gnuplot: ") + std::strerror(spawned));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error(std::string("waiting for gnuplot: ") + std::strerror(errno));
  std::string messages;
  std::error_code ignored;
  if (fs::exists(log, ignored)) messages = read_file(log);
  fs::remove(log, ignored);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
    throw GnuplotMissing("gnuplot is not installed (Debian: apt-get install gnuplot-nox)");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    // gnuplot ends with the message that matters ("script.gp" line N: …).
    std::string last;
    for (const std::string_view line : split(messages, '\n'))
      if (!trim(line).empty()) last = std::string(trim(line));
    throw Error("gnuplot failed" + (last.empty() ? std::string() : ": " + last));
  }
  return messages;
}

std::string image_terminal(const fs::path& dir) {
  const std::string terminals = run_gnuplot(dir, {"-e", "print GPVAL_TERMINALS"});
  const auto has = [&](std::string_view name) {
    for (const std::string_view word : split_whitespace(terminals))
      if (word == name) return true;
    return false;
  };
  if (has("pngcairo")) return "pngcairo";
  if (has("png")) return "png";
  if (has("svg")) return "svg";
  throw Error("this gnuplot can write neither PNG nor SVG images (install gnuplot-nox)");
}

std::string image_extension(const std::string& terminal) { return terminal == "svg" ? "svg" : "png"; }

}  // namespace lipmotion
