#include "align/boundary_figure.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/gnuplot.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;
namespace {

constexpr int kBinMs = 10;
constexpr int kRangeMs = 200;
constexpr int kToleranceStepMs = 5;
// Times are multiples of 10 ms read from text: a hair of slack so that 20 ms counts as 20 ms.
constexpr double kSlackMs = 1e-6;

enum Kind { kFirstStart, kInner, kLastEnd, kKinds };

std::array<std::vector<double>, kKinds> errors_by_kind(const std::vector<ClipBoundaryErrors>& clips) {
  std::array<std::vector<double>, kKinds> kinds;
  for (const ClipBoundaryErrors& errors : clips) {
    if (errors.empty()) continue;
    kinds[kFirstStart].push_back(1000.0 * errors.front());
    kinds[kLastEnd].push_back(1000.0 * errors.back());
    for (std::size_t i = 1; i + 1 < errors.size(); ++i) kinds[kInner].push_back(1000.0 * errors[i]);
  }
  return kinds;
}

double percent(std::size_t part, std::size_t whole) {
  return whole == 0 ? 0.0 : 100.0 * static_cast<double>(part) / static_cast<double>(whole);
}

}  // namespace

std::string boundary_figure_data(const std::vector<ClipBoundaryErrors>& clips) {
  const auto kinds = errors_by_kind(clips);
  constexpr int kBins = 2 * kRangeMs / kBinMs + 1;
  std::array<std::array<std::size_t, kBins>, kKinds> counts{};
  for (int k = 0; k < kKinds; ++k)
    for (const double e : kinds[k]) {
      const int bin = std::clamp(static_cast<int>(std::lround(e / kBinMs)), -kRangeMs / kBinMs, kRangeMs / kBinMs);
      ++counts[k][bin + kRangeMs / kBinMs];
    }
  std::string data = fmt::format(
      "# Word-boundary errors of lipmotion aligner evaluate (aligned - reference), {} first starts, {} inner, "
      "{} last ends.\n# index 0: error bin centre (ms, {} ms bins; the end bins hold all beyond ±{} ms), then the "
      "share of each kind's boundaries in the bin (%): first_start inner last_end\n",
      kinds[kFirstStart].size(), kinds[kInner].size(), kinds[kLastEnd].size(), kBinMs, kRangeMs);
  for (int b = 0; b < kBins; ++b)
    data += fmt::format(
        "{} {:.3f} {:.3f} {:.3f}\n", b * kBinMs - kRangeMs, percent(counts[kFirstStart][b], kinds[kFirstStart].size()),
        percent(counts[kInner][b], kinds[kInner].size()), percent(counts[kLastEnd][b], kinds[kLastEnd].size()));
  data += "\n\n# index 1: tolerance (ms), then the share of boundaries within it (%): all first_start inner last_end\n";
  const std::size_t total = kinds[kFirstStart].size() + kinds[kInner].size() + kinds[kLastEnd].size();
  for (int t = 0; t <= kRangeMs; t += kToleranceStepMs) {
    std::array<std::size_t, kKinds> within{};
    for (int k = 0; k < kKinds; ++k)
      within[k] = static_cast<std::size_t>(
          std::count_if(kinds[k].begin(), kinds[k].end(), [&](double e) { return std::abs(e) <= t + kSlackMs; }));
    data +=
        fmt::format("{} {:.3f} {:.3f} {:.3f} {:.3f}\n", t, percent(within[0] + within[1] + within[2], total),
                    percent(within[kFirstStart], kinds[kFirstStart].size()),
                    percent(within[kInner], kinds[kInner].size()), percent(within[kLastEnd], kinds[kLastEnd].size()));
  }
  return data;
}

std::string boundary_figure_script(const std::vector<ClipBoundaryErrors>& clips, const std::string& data_file,
                                   const std::string& image, const std::string& terminal) {
  std::size_t boundaries = 0, within_20ms = 0, within_40ms = 0;
  for (const ClipBoundaryErrors& errors : clips)
    for (const double e : errors) {
      ++boundaries;
      within_20ms += std::abs(1000.0 * e) <= 20 + kSlackMs;
      within_40ms += std::abs(1000.0 * e) <= 40 + kSlackMs;
    }
  const std::string title =
      fmt::format("Word boundaries against the reference: {} boundaries, {:.1f}% within 20 ms, {:.1f}% within 40 ms",
                  boundaries, percent(within_20ms, boundaries), percent(within_40ms, boundaries));
  return fmt::format(
      "# Word-boundary errors of lipmotion aligner evaluate. Restyle freely and redraw with: gnuplot {script}\n"
      "set terminal {terminal} size 1200,480\n"
      "set output '{image}'\n"
      "set multiplot layout 1,2 title '{title}'\n"
      "set key top left\n"
      "set grid\n"
      "set title 'Signed error (aligned - reference)'\n"
      "set xlabel 'error (ms); the end bins hold all beyond +-{range} ms'\n"
      "set ylabel 'boundaries of the kind (%)'\n"
      "set xrange [-{range_pad}:{range_pad}]\n"
      "plot '{data}' index 0 using 1:3 with histeps linewidth 2 linecolor rgb '#4477aa' title 'inner junctions', \\\n"
      "     '' index 0 using 1:2 with histeps linewidth 2 linecolor rgb '#ee6677' title 'first word start', \\\n"
      "     '' index 0 using 1:4 with histeps linewidth 2 linecolor rgb '#228833' title 'last word end'\n"
      "set title 'Within a tolerance'\n"
      "set xlabel 'tolerance (ms)'\n"
      "set ylabel 'boundaries within the tolerance (%)'\n"
      "set key bottom right\n"
      "set xrange [0:{range}]\n"
      "set yrange [0:100]\n"
      "set arrow from 20, graph 0 to 20, graph 1 nohead dashtype 2\n"
      "set arrow from 40, graph 0 to 40, graph 1 nohead dashtype 2\n"
      "plot '{data}' index 1 using 1:2 with lines linewidth 3 linecolor rgb 'black' title 'all', \\\n"
      "     '' index 1 using 1:4 with lines linewidth 2 linecolor rgb '#4477aa' title 'inner junctions', \\\n"
      "     '' index 1 using 1:3 with lines linewidth 2 linecolor rgb '#ee6677' title 'first word start', \\\n"
      "     '' index 1 using 1:5 with lines linewidth 2 linecolor rgb '#228833' title 'last word end'\n"
      "unset multiplot\n",
      fmt::arg("title", title), fmt::arg("script", fs::path(image).replace_extension(".gp").string()),
      fmt::arg("terminal", terminal), fmt::arg("image", image), fmt::arg("data", data_file),
      fmt::arg("range", kRangeMs), fmt::arg("range_pad", kRangeMs + kBinMs));
}

void write_boundary_figure(const std::vector<ClipBoundaryErrors>& clips, const fs::path& image) {
  const fs::path dir = image.parent_path().empty() ? fs::path(".") : image.parent_path();
  ensure_directory(dir);
  const StagingFolder staging(dir);
  const std::string name = image.filename().string();
  const std::string data = fs::path(name).replace_extension(".dat").string();
  const std::string script = fs::path(name).replace_extension(".gp").string();
  std::string terminal = "svg";
  std::string problem;
  if (image.extension() == ".png") {
    try {
      terminal = image_terminal(staging.path());
      if (terminal == "svg") problem = "this gnuplot cannot write PNG images (write .svg, or install gnuplot-nox)";
    } catch (const Error& error) {
      problem = error.what();
    }
  }
  write_text_atomically(staging.path() / data, boundary_figure_data(clips));
  write_text_atomically(staging.path() / script, boundary_figure_script(clips, data, name, terminal));
  if (problem.empty()) {
    try {
      run_gnuplot(staging.path(), {script});
      if (!fs::exists(staging.path() / name)) problem = "gnuplot wrote no " + name;
    } catch (const Error& error) {
      problem = error.what();
    }
  }
  std::vector<std::string> written = {data, script};
  if (problem.empty()) written.push_back(name);
  for (const std::string& file : written) {
    std::error_code error;
    fs::rename(staging.path() / file, dir / file, error);
    if (error) throw Error("cannot move the figure's file into place: " + error.message(), dir / file);
  }
  if (!problem.empty()) {
    // An image of an earlier run would contradict the new numbers.
    std::error_code ignored;
    fs::remove(image, ignored);
    throw Error(
        fmt::format("the figure's data and script were written ({}, {}), but not the image: {}", data, script, problem),
        image);
  }
}

}  // namespace lipmotion::align
