#include "core/atomic_file.hpp"

#include <unistd.h>
#include <atomic>
#include <random>
#include <string>
#include <system_error>

#include "core/error.hpp"

namespace lipmotion {
namespace fs = std::filesystem;
namespace {

fs::path temporary_name_for(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  const std::string suffix =
      ".tmp." + std::to_string(::getpid()) + "." + std::to_string(salt) + "." + std::to_string(counter++);
  return target.parent_path() / (target.filename().string() + suffix);
}

}  // namespace

AtomicOutput::AtomicOutput(fs::path target, bool binary) : target_(std::move(target)) {
  if (target_.empty() || target_.filename().empty()) throw UsageError("empty output path");
  std::error_code ec;
  if (fs::is_directory(target_, ec)) throw Error("output is a folder, expected a file", target_);
  const fs::path parent = target_.parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw Error("cannot write: folder " + parent.string() + " does not exist", target_);
  temporary_ = temporary_name_for(target_);
  stream_.open(temporary_, std::ios::out | std::ios::trunc | (binary ? std::ios::binary : std::ios::openmode{}));
  if (!stream_) throw Error("cannot create output file", target_);
}

AtomicOutput::~AtomicOutput() {
  if (committed_) return;
  stream_.close();
  std::error_code ec;
  fs::remove(temporary_, ec);
}

void AtomicOutput::commit() {
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok || stream_.fail()) throw Error("write failed (disk full?)", target_);
  std::error_code ec;
  fs::rename(temporary_, target_, ec);
  if (ec) throw Error("cannot replace output file: " + ec.message(), target_);
  committed_ = true;
}

void write_atomically(const fs::path& target, const std::function<void(std::ostream&)>& write, bool binary) {
  AtomicOutput out(target, binary);
  write(out.stream());
  out.commit();
}

void write_text_atomically(const fs::path& target, std::string_view text) {
  write_atomically(target,
                   [text](std::ostream& os) { os.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

void ensure_not_an_input(const fs::path& output, std::span<const fs::path> inputs) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(output, ec);
  for (const fs::path& input : inputs) {
    std::error_code ec_in;
    const bool same = fs::exists(output, ec_in) && fs::exists(input, ec_in) ? fs::equivalent(output, input, ec_in)
                                                                            : out == fs::weakly_canonical(input, ec_in);
    if (same) throw UsageError("output would overwrite an input", output);
  }
}

void ensure_not_an_input(const fs::path& output, std::initializer_list<fs::path> inputs) {
  ensure_not_an_input(output, std::span<const fs::path>(inputs.begin(), inputs.size()));
}

void ensure_directory(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create folder: " + ec.message(), dir);
}

StagingFolder::StagingFolder(const fs::path& dir) : path_(dir / (".staging-" + std::to_string(::getpid()))) {
  std::error_code error;
  fs::remove_all(path_, error);
  if (!fs::create_directory(path_, error) || error)
    throw Error("cannot create a staging folder in it: " + error.message(), dir);
}

StagingFolder::~StagingFolder() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

}  // namespace lipmotion
