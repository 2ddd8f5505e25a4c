// `lipmotion mfcc` on the embedded GRID sample: formats, options, several files, and how it fails.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::run_cli;

// bbie9s.mpg's sound: 114 MP2 frames of 1152 samples at 44.1 kHz, 47648 samples at 16 kHz, so
// floor((47648 - 400) / 160) + 1 frames.
constexpr int kGridFrames = 296;

class MfccCommandTest : public testing::TempDirTest {
 protected:
  fs::path clip() const { return testing::sample_video("bbie9s"); }

  // The command failed with exit code `code` and one error line holding `part`, and left no file
  // in the temporary folder other than `inputs`.
  ::testing::AssertionResult fails_cleanly(const std::vector<std::string>& args, int code, const std::string& part,
                                           std::size_t inputs = 0) const {
    if (auto failed = testing::is_one_error_line(run_cli(args), part, code); !failed) return failed;
    const std::size_t left = testing::list_files(temp_dir()).size();
    if (left != inputs) return ::testing::AssertionFailure() << left << " files in the folder, expected " << inputs;
    return ::testing::AssertionSuccess();
  }
};

std::int64_t big_endian(const std::string& bytes, std::size_t at, int size) {
  std::int64_t value = 0;
  for (int i = 0; i < size; ++i)
    value = (value << 8) | static_cast<unsigned char>(bytes[at + static_cast<std::size_t>(i)]);
  return value;
}

void write_wav_header(const fs::path& path, int rate, std::uint32_t samples, const std::vector<std::int16_t>& data) {
  std::ofstream out(path, std::ios::binary);
  const auto put = [&](std::uint32_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.put(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  out.write("RIFF", 4);
  put(36 + samples * 2, 4);
  out.write("WAVEfmt ", 8);
  put(16, 4), put(1, 2), put(1, 2), put(static_cast<std::uint32_t>(rate), 4),
      put(static_cast<std::uint32_t>(rate) * 2, 4);
  put(2, 2), put(16, 2);
  out.write("data", 4);
  put(samples * 2, 4);
  for (std::int16_t s : data) put(static_cast<std::uint16_t>(s), 2);
}

TEST_F(MfccCommandTest, CsvHasTheContractsHeaderAndHtksFrameCount) {
  const auto r = run_cli({"mfcc", clip().string(), "-o", temp("clip.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const std::string csv = read_file(temp("clip.csv"));
  const auto lines = split(trim(csv), '\n');
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kGridFrames) + 1);
  EXPECT_EQ(lines[0], "t,c1,c2,c3,c4,c5,c6,c7,c8,c9,c10,c11,c12,c0");
  EXPECT_EQ(split(lines[1], ',')[0], "0.000");
  EXPECT_EQ(split(lines[2], ',')[0], "0.010");
  EXPECT_EQ(split(lines.back(), ',').size(), 14u);
  // C0 of speech at 16-bit scale is well above the floor.
  EXPECT_GT(*parse_number(split(lines[100], ',')[13]), 20.0);
}

TEST_F(MfccCommandTest, HtkFileHeaderAndAgreementWithCsv) {
  ASSERT_EQ(run_cli({"mfcc", clip().string(), "-o", temp("clip.mfc").string()}).exit_code, 0);
  ASSERT_EQ(run_cli({"mfcc", clip().string(), "-o", temp("clip.csv").string()}).exit_code, 0);
  const std::string htk = read_file(temp("clip.mfc"));
  ASSERT_EQ(htk.size(), 12u + kGridFrames * 13u * 4u);
  EXPECT_EQ(big_endian(htk, 0, 4), kGridFrames);
  EXPECT_EQ(big_endian(htk, 4, 4), 100000);
  EXPECT_EQ(big_endian(htk, 8, 2), 52);
  EXPECT_EQ(big_endian(htk, 10, 2), 6 + 8192);  // MFCC_0
  const auto row = split(split(trim(read_file(temp("clip.csv"))), '\n')[51], ',');
  for (std::size_t j = 0; j < 13; ++j) {
    const auto bits = static_cast<std::uint32_t>(big_endian(htk, 12 + (50 * 13 + j) * 4, 4));
    float value;
    std::memcpy(&value, &bits, 4);
    EXPECT_NEAR(value, *parse_number(row[j + 1]), 1e-5 * std::max(1.0f, std::abs(value))) << j;
  }
}

TEST_F(MfccCommandTest, ConfigFileThenOptions) {
  std::ofstream(temp("htk.cfg")) << "# HTK config\nHPARM: TARGETKIND = MFCC_0\nNUMCHANS = 24\nNUMCEPS = 12\n";
  const auto r =
      run_cli({"mfcc", clip().string(), "-o", temp("clip.htk").string(), "--config", temp("htk.cfg").string(), "--kind",
               "MFCC_E_D_A", "--NUMCEPS", "10", "--TARGETRATE", "200000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string htk = read_file(temp("clip.htk"));
  EXPECT_EQ(big_endian(htk, 0, 4), (47648 - 400) / 320 + 1);
  EXPECT_EQ(big_endian(htk, 4, 4), 200000);
  EXPECT_EQ(big_endian(htk, 8, 2), (10 + 1) * 3 * 4);
  EXPECT_EQ(big_endian(htk, 10, 2), 6 + 64 + 256 + 512);  // MFCC_E_D_A
}

TEST_F(MfccCommandTest, WavAtItsOwnRate) {
  std::vector<std::int16_t> samples(8000);
  std::mt19937 generator(1);
  std::normal_distribution<float> noise(0.0f, 2000.0f);
  for (auto& s : samples) s = static_cast<std::int16_t>(noise(generator));
  write_wav_header(temp("noise.wav"), 8000, 8000, samples);
  const auto r =
      run_cli({"mfcc", temp("noise.wav").string(), "-o", temp("noise.csv").string(), "--sample-rate", "8000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 25 ms windows and 10 ms steps at 8 kHz: 200 and 80 samples.
  EXPECT_EQ(split(trim(read_file(temp("noise.csv"))), '\n').size(), (8000u - 200u) / 80u + 1u + 1u);
}

TEST_F(MfccCommandTest, SeveralFilesIntoAFolder) {
  const auto r =
      run_cli({"mfcc", testing::sample_video("bbie9s").string(), testing::sample_video("bbir7s").string(),
               testing::sample_video("bbwg2p").string(), "-o", temp("features").string(), "--format", "csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* id : {"bbie9s", "bbir7s", "bbwg2p"}) {
    EXPECT_EQ(split(read_file(temp("features") / (std::string(id) + ".csv")), '\n')[0].substr(0, 6), "t,c1,c") << id;
  }
  EXPECT_TRUE(
      fails_cleanly({"mfcc", clip().string(), clip().string(), "-o", temp("again").string()}, 2, "share the name", 3));
  // An input inside the output folder with the output's name.
  std::filesystem::copy_file(temp("features") / "bbie9s.csv", temp("features") / "bbwg2p.csv",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_TRUE(
      fails_cleanly({"mfcc", testing::sample_video("bbie9s").string(), (temp("features") / "bbwg2p.csv").string(), "-o",
                     temp("features").string(), "--format", "csv"},
                    2, "would overwrite an input", 3));
}

TEST_F(MfccCommandTest, BadInputFilesFailWithOneLineAndNoOutput) {
  const auto out = temp("out.mfc").string();
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("absent.wav").string(), "-o", out}, 1, "absent.wav: no such file"));

  std::ofstream(temp("empty.wav")).close();
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("empty.wav").string(), "-o", out}, 1, "empty.wav: not a media file", 1));

  std::string garbage(20000, '\0');
  std::mt19937 generator(3);
  for (char& c : garbage) c = static_cast<char>(generator());
  std::ofstream(temp("garbage.mp4"), std::ios::binary) << garbage;
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("garbage.mp4").string(), "-o", out}, 1, "garbage.mp4: ", 2));

  const std::string video = read_file(clip());
  std::ofstream(temp("cut.mpg"), std::ios::binary) << video.substr(0, 3000);
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("cut.mpg").string(), "-o", out}, 1, "cut.mpg: no audio stream", 3));

  write_wav_header(temp("zero.wav"), 16000, 0, {});
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("zero.wav").string(), "-o", out}, 1, "zero.wav: no audio samples", 4));

  write_wav_header(temp("cut.wav"), 16000, 16000, std::vector<std::int16_t>(4000, 7));
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("cut.wav").string(), "-o", out}, 1, "cut.wav: truncated", 5));

  write_wav_header(temp("short.wav"), 16000, 200, std::vector<std::int16_t>(200, 7));
  EXPECT_TRUE(
      fails_cleanly({"mfcc", temp("short.wav").string(), "-o", out}, 1, "short.wav: the audio (200 samples)", 6));

  const std::string silent = temp("silent.mpg").string();
  ASSERT_EQ(
      std::system(
          ("ffmpeg -nostdin -loglevel error -i '" + clip().string() + "' -an -c:v copy '" + silent + "'").c_str()),
      0);
  EXPECT_TRUE(fails_cleanly({"mfcc", silent, "-o", out}, 1, "silent.mpg: no audio stream", 7));

  std::ofstream(temp("bad.cfg")) << "NUMCHANS = 26\nWINDOWSIZE = long\n";
  EXPECT_TRUE(fails_cleanly({"mfcc", clip().string(), "-o", out, "--config", temp("bad.cfg").string()}, 1,
                            "bad.cfg: line 2: WINDOWSIZE must be a number", 8));
}

TEST_F(MfccCommandTest, AbsurdOptionsAreUsageErrors) {
  const auto out = temp("out.mfc").string();
  const std::string in = clip().string();
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--sample-rate", "0"}, 2, "sample rate"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--sample-rate", "fast"}, 2, "sample-rate"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--NUMCHANS", "0"}, 2, "NUMCHANS"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--NUMCEPS", "40"}, 2, "NUMCEPS"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--TARGETRATE", "-1"}, 2, "TARGETRATE"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--kind", "MFCC_Q"}, 2, "unknown qualifier _Q"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", out, "--HIFREQ", "12000"}, 2, "HIFREQ"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in, "-o", temp("out.txt").string()}, 2, "unknown output format"));
  EXPECT_TRUE(fails_cleanly({"mfcc", in}, 2, "--output"));
}

TEST_F(MfccCommandTest, RefusesToOverwriteItsInput) {
  write_wav_header(temp("speech.wav"), 16000, 1600, std::vector<std::int16_t>(1600, 100));
  std::filesystem::copy_file(temp("speech.wav"), temp("speech.mfc"));
  const std::string before = read_file(temp("speech.mfc"));
  EXPECT_TRUE(fails_cleanly({"mfcc", temp("speech.mfc").string(), "-o", temp("speech.mfc").string()}, 2,
                            "would overwrite an input", 2));
  EXPECT_EQ(read_file(temp("speech.mfc")), before);
  std::ofstream(temp("htk.csv")) << "NUMCHANS = 26\n";
  EXPECT_TRUE(fails_cleanly(
      {"mfcc", temp("speech.wav").string(), "-o", temp("htk.csv").string(), "--config", temp("htk.csv").string()}, 2,
      "would overwrite an input", 3));
}

}  // namespace
}  // namespace lipmotion
