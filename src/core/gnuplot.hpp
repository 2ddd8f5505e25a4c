// Drawing figures with the gnuplot program (Debian gnuplot-nox): the evaluation and survey reports, the aligner's error
// figure.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace lipmotion {

// gnuplot is not installed (not on PATH).
class GnuplotMissing : public Error {
 public:
  using Error::Error;
};

// Runs `gnuplot ARGS…` in `dir` (stdin empty, stdout discarded) and returns what it wrote on
// stderr (gnuplot's `print` goes there). GnuplotMissing when there is no gnuplot; Error with
// gnuplot's first message when it fails.
std::string run_gnuplot(const std::filesystem::path& dir, const std::vector<std::string>& args);

// The best image terminal this gnuplot has: "pngcairo", else "png", else "svg".
std::string image_terminal(const std::filesystem::path& dir);

// The file extension of a terminal's images: "png" or "svg".
std::string image_extension(const std::string& terminal);

}  // namespace lipmotion
