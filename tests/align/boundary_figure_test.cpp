#include "align/boundary_figure.hpp"

#include <gtest/gtest.h>

#include "core/text.hpp"

namespace lipmotion::align {
namespace {

// The data line of `data` that starts with `first` (a bin centre or a tolerance) in block `index`.
std::string data_line(const std::string& data, int index, const std::string& first) {
  int block = 0;
  std::string previous;
  for (const std::string_view line : split(data, '\n')) {
    if (line.empty() && previous.empty()) ++block;
    previous = std::string(line);
    if (block == index && line.starts_with(first + " ")) return std::string(line);
  }
  return {};
}

TEST(BoundaryFigure, DataCountsEachKindInItsBinsAndTolerances) {
  // Two clips of two words: [start 1, end 1, start 2, end 2], seconds.
  const std::vector<ClipBoundaryErrors> clips = {{0.010, 0.0, -0.030, 0.250}, {-0.500, 0.020, 0.021, -0.050}};
  const std::string data = boundary_figure_data(clips);
  // First starts +10 and -500 (the latter in the -200 end bin); last ends +250 (the +200 bin) and -50.
  EXPECT_EQ(data_line(data, 0, "10"), "10 50.000 0.000 0.000");
  EXPECT_EQ(data_line(data, 0, "-200"), "-200 50.000 0.000 0.000");
  EXPECT_EQ(data_line(data, 0, "200"), "200 0.000 0.000 50.000");
  EXPECT_EQ(data_line(data, 0, "-50"), "-50 0.000 0.000 50.000");
  // Inner: 0, -30, +20, +21 ms: +21 rounds into the +20 bin with +20.
  EXPECT_EQ(data_line(data, 0, "0"), "0 0.000 25.000 0.000");
  EXPECT_EQ(data_line(data, 0, "20"), "20 0.000 50.000 0.000");
  EXPECT_EQ(data_line(data, 0, "-30"), "-30 0.000 25.000 0.000");
  // Within 20 ms: 10, 0, 20 of the 8 boundaries (21 is out); within 50: also -30, 21, -50.
  EXPECT_EQ(data_line(data, 1, "20"), "20 37.500 50.000 50.000 0.000");
  EXPECT_EQ(data_line(data, 1, "50"), "50 75.000 50.000 100.000 50.000");
  EXPECT_EQ(data_line(data, 1, "200"), "200 75.000 50.000 100.000 50.000");
}

TEST(BoundaryFigure, ScriptDrawsTheImageFromTheData) {
  const std::string script = boundary_figure_script({{0.0, 0.1}}, "errors.dat", "errors.svg", "svg");
  EXPECT_NE(script.find("set terminal svg"), std::string::npos);
  EXPECT_NE(script.find("set output 'errors.svg'"), std::string::npos);
  EXPECT_NE(script.find("plot 'errors.dat' index 1"), std::string::npos);
  EXPECT_NE(script.find("2 boundaries, 50.0% within 20 ms, 50.0% within 40 ms"), std::string::npos);
}

}  // namespace
}  // namespace lipmotion::align
