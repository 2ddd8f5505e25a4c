#include "speaker/work_cache.hpp"

#include <fstream>
#include <sstream>
#include <system_error>

#include "core/atomic_file.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;

fs::path key_path_for(const fs::path& output) { return fs::path(output.string() + ".key"); }

bool is_fresh(const fs::path& output, const nlohmann::json& key) {
  std::error_code error;
  if (!fs::exists(output, error)) return false;
  std::ifstream in(key_path_for(output));
  if (!in) return false;
  std::stringstream text;
  text << in.rdbuf();
  return text.str() == key.dump() + "\n";
}

void record_key(const fs::path& output, const nlohmann::json& key) {
  write_text_atomically(key_path_for(output), key.dump() + "\n");
}

}  // namespace lipmotion::speaker
