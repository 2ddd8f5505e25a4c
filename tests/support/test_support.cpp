#include "support/test_support.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace lipmotion::testing {
namespace fs = std::filesystem;

fs::path source_dir() { return LIPMOTION_SOURCE_DIR; }
fs::path sample_dir() { return source_dir() / "data" / "grid_s1"; }
fs::path sample_video(const std::string& id) { return sample_dir() / "video" / (id + ".mpg"); }
fs::path sample_align(const std::string& id) { return sample_dir() / "align" / (id + ".align"); }

std::vector<std::string> sample_ids() {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(sample_dir() / "align")) ids.push_back(entry.path().stem().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

fs::path shipped_model_file(const std::string& file) { return source_dir() / "models" / "grid_s1" / file; }

fs::path shared_corpus_dir() {
  // LIPMOTION_GRID_CORPUS points elsewhere (e.g. from a git worktree); CI has ../shared.
  const char* env = std::getenv("LIPMOTION_GRID_CORPUS");
  const fs::path dir = env && *env ? fs::path(env) : source_dir().parent_path() / "shared" / "data" / "grid_s1";
  return fs::is_directory(dir) ? dir : fs::path{};
}

fs::path lipmotion_binary() { return LIPMOTION_BINARY; }

CliResult run_cli(const std::vector<std::string>& args, const std::string& input, const CliOptions& how) {
  std::vector<std::string> argv{LIPMOTION_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_program(argv, input, how);
}

CliResult run_program(const std::vector<std::string>& program, const std::string& input, const CliOptions& how) {
  std::vector<std::string> argv_storage = program;
  std::vector<char*> argv;
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);

  int in_pipe[2], out_pipe[2], err_pipe[2];
  if (pipe(in_pipe) || pipe(out_pipe) || pipe(err_pipe)) return {};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in_pipe[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  for (int fd : {in_pipe[0], in_pipe[1], out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]})
    posix_spawn_file_actions_addclose(&actions, fd);
  if (!how.working_dir.empty()) posix_spawn_file_actions_addchdir_np(&actions, how.working_dir.c_str());
  std::vector<std::string> env_storage;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    const bool replaced = std::any_of(how.env.begin(), how.env.end(),
                                      [&](const auto& kv) { return entry.rfind(kv.first + "=", 0) == 0; });
    if (!replaced) env_storage.push_back(entry);
  }
  for (const auto& [name, value] : how.env)
    if (!value.empty()) env_storage.push_back(name + "=" + value);
  std::vector<char*> envp;
  for (auto& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(in_pipe[0]);
  close(out_pipe[1]);
  close(err_pipe[1]);
  CliResult result;
  if (spawned != 0) {
    close(in_pipe[1]);
    close(out_pipe[0]);
    close(err_pipe[0]);
    result.err = "cannot start " + argv_storage[0];
    return result;
  }
  // Feed stdin and drain both outputs together so that no pipe fills up and blocks the child.
  std::size_t written = 0;
  if (input.empty()) {
    close(in_pipe[1]);
    in_pipe[1] = -1;
  } else {
    fcntl(in_pipe[1], F_SETFL, O_NONBLOCK);
  }
  std::array<pollfd, 3> fds{{{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}, {in_pipe[1], POLLOUT, 0}}};
  int open_outputs = 2;
  std::array<char, 65536> buffer;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(how.kill_after_seconds);
  bool killed = false;
  while (open_outputs > 0) {
    const nfds_t n = in_pipe[1] >= 0 ? 3 : 2;
    int wait_ms = -1;
    if (how.kill_after_seconds > 0 && !killed) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        kill(pid, SIGKILL);
        killed = true;
      } else {
        wait_ms = static_cast<int>(left.count());
      }
    }
    const int ready = poll(fds.data(), n, wait_ms);
    if (ready < 0) break;
    if (ready == 0) continue;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP))) continue;
      const ssize_t got = read(fds[k].fd, buffer.data(), buffer.size());
      if (got <= 0) {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open_outputs;
      } else {
        (k == 0 ? result.out : result.err).append(buffer.data(), static_cast<std::size_t>(got));
        if (k == 1 && !killed && !how.kill_when_err_has.empty() &&
            result.err.find(how.kill_when_err_has) != std::string::npos) {
          kill(pid, SIGKILL);
          killed = true;
        }
      }
    }
    if (n == 3 && (fds[2].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t put = write(in_pipe[1], input.data() + written, input.size() - written);
      if (put > 0) written += static_cast<std::size_t>(put);
      if (put < 0 || written == input.size()) {
        close(in_pipe[1]);
        in_pipe[1] = -1;
      }
    }
  }
  if (in_pipe[1] >= 0) close(in_pipe[1]);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

::testing::AssertionResult is_one_error_line(const CliResult& result, const std::string& part, int exit_code) {
  if (result.exit_code != exit_code)
    return ::testing::AssertionFailure() << "exit " << result.exit_code << ", expected " << exit_code << ": "
                                         << result.err;
  if (result.err.rfind("lipmotion: error: ", 0) != 0 || std::count(result.err.begin(), result.err.end(), '\n') != 1)
    return ::testing::AssertionFailure() << "not one error line: " << result.err;
  if (result.err.find(part) == std::string::npos)
    return ::testing::AssertionFailure() << "no '" << part << "' in " << result.err;
  return ::testing::AssertionSuccess();
}

void write_wav(const fs::path& file, const std::vector<std::int16_t>& samples, int sample_rate) {
  std::ofstream out(file, std::ios::binary);
  const auto put = [&](std::uint32_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.put(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  const auto data_bytes = static_cast<std::uint32_t>(samples.size() * 2);
  const auto rate = static_cast<std::uint32_t>(sample_rate);
  out.write("RIFF", 4);
  put(36 + data_bytes, 4);
  out.write("WAVEfmt ", 8);
  put(16, 4), put(1, 2), put(1, 2), put(rate, 4), put(rate * 2, 4), put(2, 2), put(16, 2);
  out.write("data", 4);
  put(data_bytes, 4);
  for (std::int16_t s : samples) put(static_cast<std::uint16_t>(s), 2);
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

void TempDirTest::SetUp() {
  std::random_device rd;
  dir_ = fs::temp_directory_path() / ("lipmotion-test-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(dir_);
}

void TempDirTest::TearDown() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

std::string file_contents(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in || !fs::is_regular_file(file)) throw std::runtime_error(file.string() + ": missing or unreadable");
  std::ostringstream content;
  content << in.rdbuf();
  return std::move(content).str();
}

void write_file(const fs::path& file, const std::string& content) {
  std::ofstream out(file, std::ios::binary);
  out << content;
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

std::vector<fs::path> list_files(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(dir, ec))
    if (entry.is_regular_file()) files.push_back(entry.path());
  return files;
}

}  // namespace lipmotion::testing
