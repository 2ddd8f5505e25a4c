// The figure of `aligner evaluate --figure`: where the word boundaries fall against the reference,
// for the utterance's first start, the inner junctions and the last end, drawn by gnuplot.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lipmotion::align {

// Signed boundary errors (aligned - reference, seconds) of one clip, in the order `aligner
// evaluate` measures them: each word's start, then its end.
using ClipBoundaryErrors = std::vector<double>;

// The figure's data: histograms of the signed errors (10 ms bins, errors beyond ±200 ms in the end
// bins) and the cumulative share of boundaries within each tolerance (0-200 ms), by kind.
std::string boundary_figure_data(const std::vector<ClipBoundaryErrors>& clips);

// The gnuplot script that draws `image` (its extension picks PNG or SVG) from `data_file`.
std::string boundary_figure_script(const std::vector<ClipBoundaryErrors>& clips, const std::string& data_file,
                                   const std::string& image, const std::string& terminal);

// Writes IMAGE (PNG for .png, else SVG) with its data (IMAGE's stem + .dat) and script (+ .gp) beside it,
// all atomically. When gnuplot is missing or fails, the data and script are still written and an
// Error says so.
void write_boundary_figure(const std::vector<ClipBoundaryErrors>& clips, const std::filesystem::path& image);

}  // namespace lipmotion::align
