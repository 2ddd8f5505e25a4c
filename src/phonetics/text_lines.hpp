// Reading the text formats of this stage strictly: the whole file, checked to be non-empty UTF-8
// text, then walked line by line with line numbers for the error messages.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace lipmotion::phonetics {

// The file's text without a UTF-8 byte-order mark. Error naming the file when it is missing,
// empty (or only blanks), contains NUL bytes (binary data) or is not valid UTF-8, the latter two
// with the line where the bad byte is. A UTF-16 file (byte-order mark, as Praat writes) is
// converted to UTF-8.
std::string read_text(const std::filesystem::path& file);

// Lines of a text, "\n" or "\r\n" terminated, counted for the error messages.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  bool next(std::string_view& line);
  std::string where() const;  // "line N"
  // "line N: message", for Error(at(...), file).
  std::string at(std::string_view message) const;

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

}  // namespace lipmotion::phonetics
