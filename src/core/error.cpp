#include "core/error.hpp"

#include <algorithm>

namespace lipmotion {
namespace {

std::string message_with_file(const std::string& message, const std::filesystem::path& file) {
  if (file.empty()) return message;
  return file.string() + ": " + message;
}

template <typename Visit>
void visit_chain(const std::exception& e, Visit&& visit) {
  visit(e);
  try {
    std::rethrow_if_nested(e);
  } catch (const std::exception& inner) {
    visit_chain(inner, visit);
  } catch (...) {
  }
}

}  // namespace

Error::Error(const std::string& message, std::filesystem::path file)
    : std::runtime_error(message_with_file(message, file)), file_(std::move(file)) {}

std::string describe(const std::exception& e) {
  std::string line;
  visit_chain(e, [&line](const std::exception& x) {
    std::string part = x.what();
    if (part.empty()) return;
    if (!line.empty()) line += ": ";
    line += part;
  });
  std::replace(line.begin(), line.end(), '\n', ' ');
  return line;
}

bool is_usage_error(const std::exception& e) {
  bool usage = false;
  visit_chain(e,
              [&usage](const std::exception& x) { usage = usage || dynamic_cast<const UsageError*>(&x) != nullptr; });
  return usage;
}

}  // namespace lipmotion
