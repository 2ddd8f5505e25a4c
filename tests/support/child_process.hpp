// A program run in the background by a test (the survey server, a headless browser): its stdout
// read line by line with a deadline, stopped by a signal, waited for with a deadline, so that a
// test can never hang on it.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace lipmotion::testing {

class ChildProcess {
 public:
  using Clock = std::chrono::steady_clock;

  // Starts `argv[0]` (a path, or a name looked up on PATH) with stdout to a pipe and stderr to
  // `stderr_file`.
  ChildProcess(const std::vector<std::string>& argv, const std::string& stderr_file);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();  // kills (SIGKILL) and reaps a child still running

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  // The next line of stdout, or nullopt at end of output or when the deadline passes.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // The port of the URL a lipmotion server prints on its first line once it listens
  // (http://127.0.0.1:PORT/); 0 when no such line comes by the deadline.
  int read_server_port(std::chrono::milliseconds timeout);
  // All of stdout until the child closes it, or what came before the deadline.
  std::string read_all(std::chrono::milliseconds timeout);
  void signal(int number);
  // The exit status (or 128 + signal), or nullopt when it is still running at the deadline.
  std::optional<int> wait(std::chrono::milliseconds timeout);

 private:
  // Reads what stdout has by the deadline into pending_; false at its end or the deadline.
  bool read_some(Clock::time_point deadline);

  pid_t pid_ = -1;
  int out_ = -1;
  std::string pending_;
  std::optional<int> status_;
};

}  // namespace lipmotion::testing
