// The C examples as a user builds them: against an installed prefix, with nothing but
// `pkg-config --cflags --libs lipmotion`, run from another folder with no LIPMOTION_SPEAKER (the
// library finds the speaker installed beside it), on the embedded sample's speech.
#include <algorithm>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "media/audio_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) fields.push_back(cell);
    rows.push_back(fields);
  }
  return rows;
}

// The values of column `name` (by the header row) below the header.
std::vector<double> column(const std::vector<std::vector<std::string>>& rows, const std::string& name) {
  const auto& header = rows.at(0);
  const auto at = std::find(header.begin(), header.end(), name);
  EXPECT_NE(at, header.end()) << name;
  if (at == header.end()) return {};
  const auto index = static_cast<std::size_t>(at - header.begin());
  std::vector<double> values;
  for (std::size_t r = 1; r < rows.size(); ++r) values.push_back(std::stod(rows[r].at(index)));
  return values;
}

class InstalledExamplesTest : public TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    prefix_ = temp("prefix");
    const CliResult installed = run_program(
        {"/usr/bin/cmake", "--install", lipmotion_binary().parent_path().string(), "--prefix", prefix_.string()});
    ASSERT_EQ(installed.exit_code, 0) << installed.err;
    elsewhere_ = temp("elsewhere");
    fs::create_directories(elsewhere_);
    how_.working_dir = elsewhere_;
    how_.env = {{"LIPMOTION_SPEAKER", ""}, {"LD_LIBRARY_PATH", ""}};
  }
  // Compiles the installed example `name`.c with the installed pkg-config file; the program's path.
  fs::path build_example(const std::string& name) {
    fs::path pkgconfig;
    for (const auto& entry : fs::recursive_directory_iterator(prefix_))
      if (entry.path().filename() == "lipmotion.pc") pkgconfig = entry.path().parent_path();
    EXPECT_FALSE(pkgconfig.empty()) << "no lipmotion.pc installed";
    const fs::path source = prefix_ / "share" / "doc" / "lipmotion" / "examples" / (name + ".c");
    const fs::path program = temp(name);
    CliOptions how = how_;
    how.env.emplace_back("PKG_CONFIG_PATH", pkgconfig.string());
    // The rpath stands for a system install's ldconfig: the program finds the prefix's library.
    const CliResult built = run_program(
        {"/bin/sh", "-c",
         "cc -std=c99 -Wall -Wextra -Werror -pedantic \"$0\" -o \"$1\" $(pkg-config --cflags --libs lipmotion) "
         "-Wl,-rpath,$(pkg-config --variable=libdir lipmotion)",
         source.string(), program.string()},
        {}, how);
    EXPECT_EQ(built.exit_code, 0) << built.err;
    return program;
  }
  fs::path prefix_, elsewhere_;
  CliOptions how_;
};

TEST_F(InstalledExamplesTest, TextBecomesABlendshapeCsvWithTheCommandsFrames) {
  const fs::path program = build_example("text_to_blendshapes");
  const std::string text = "bin blue at f two now";
  const CliResult ran = run_program({program.string(), text}, {}, how_);
  ASSERT_EQ(ran.exit_code, 0) << ran.err;
  const auto rows = csv_rows(ran.out);
  ASSERT_GT(rows.size(), 1u);
  EXPECT_EQ(rows[0].size(), 3u + 52u);
  const std::vector<double> jaw = column(rows, "JawOpen");

  // The installed command on the same text: the same frames, the same mouth.
  const CliResult animated = run_program(
      {(prefix_ / "bin" / "lipmotion").string(), "animate", "--text", text, "--blendshapes", "command.csv"}, {}, how_);
  ASSERT_EQ(animated.exit_code, 0) << animated.err;
  const std::vector<double> command_jaw = column(csv_rows(file_contents(elsewhere_ / "command.csv")), "JawOpen");
  ASSERT_EQ(jaw.size(), command_jaw.size());
  for (std::size_t f = 0; f < jaw.size(); ++f) EXPECT_NEAR(jaw[f], command_jaw[f], 2e-3) << "frame " << f;
  const auto [low, high] = std::minmax_element(jaw.begin(), jaw.end());
  EXPECT_GT(*high - *low, 0.2) << "the mouth moves";
}

TEST_F(InstalledExamplesTest, LivePcmBecomesFramesForTheWholeClip) {
  const fs::path program = build_example("pcm_to_frames");
  const media::AudioClip clip = media::decode_audio(sample_video("bbie9s"), 16000);
  std::string pcm;
  for (const float sample : clip.samples) {
    const auto value = static_cast<std::uint16_t>(static_cast<std::int16_t>(sample));
    pcm.push_back(static_cast<char>(value & 0xff));
    pcm.push_back(static_cast<char>(value >> 8));
  }
  const CliResult ran = run_program({program.string()}, pcm, how_);
  ASSERT_EQ(ran.exit_code, 0) << ran.err;
  const auto rows = csv_rows(ran.out);
  const double seconds = static_cast<double>(clip.samples.size()) / 16000;
  EXPECT_NEAR(static_cast<double>(rows.size() - 1), seconds * 25, 1.0) << "one frame per 40 ms of audio";
  EXPECT_EQ(rows.at(0).size(), 6u + 32u);
  const std::vector<double> jaw = column(rows, "JawOpen");
  const auto [low, high] = std::minmax_element(jaw.begin(), jaw.end());
  EXPECT_GT(*high - *low, 0.2) << "the mouth moves with the speech";
  std::size_t speech = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) speech += rows[r].at(2) != "SIL";
  EXPECT_GT(speech, rows.size() / 3) << "the recogniser heard the words";
}

}  // namespace
}  // namespace lipmotion::testing
