// Errors: one exception type that names the file it concerns. Lower layers throw; callers that
// add context nest (std::throw_with_nested); main() catches once and prints describe(e).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace lipmotion {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, std::filesystem::path file = {});
  const std::filesystem::path& file() const noexcept { return file_; }

 private:
  std::filesystem::path file_;
};

// A mistake in how the program was called (exit code 2 at the CLI).
class UsageError : public Error {
 public:
  using Error::Error;
};

// The whole chain of nested exceptions as one line: "outer: inner: innermost".
std::string describe(const std::exception& e);

// True when the exception or any exception nested in it is a UsageError.
bool is_usage_error(const std::exception& e);

}  // namespace lipmotion
