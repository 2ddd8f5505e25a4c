#include "audio/htk_file.hpp"

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::audio {
namespace {
using ::testing::HasSubstr;

class HtkFileTest : public testing::TempDirTest {
 protected:
  void write_bytes(const std::string& name, const std::string& bytes) {
    std::ofstream(temp(name), std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
};

HtkParameters small_file() {
  HtkParameters p;
  p.kind = ParameterKind::parse("MFCC_0");
  p.sample_period = 100000;
  p.features.resize(2, 2);
  p.features << 1.0, -2.0, 0.5, 3.25;
  return p;
}

TEST_F(HtkFileTest, HeaderAndDataAreBigEndian) {
  std::ostringstream out;
  write_htk_parameters(out, small_file());
  const std::string expected{
      "\x00\x00\x00\x02"  // 2 frames
      "\x00\x01\x86\xa0"  // 100000 x 100 ns
      "\x00\x08"          // 8 bytes per frame
      "\x20\x06"          // MFCC_0 = 6 + 8192
      "\x3f\x80\x00\x00"
      "\xc0\x00\x00\x00"  // 1.0, -2.0
      "\x3f\x00\x00\x00"
      "\x40\x50\x00\x00",  // 0.5, 3.25
      28};
  EXPECT_EQ(out.str(), expected);
}

TEST_F(HtkFileTest, RoundTrip) {
  HtkParameters p;
  p.kind = ParameterKind::parse("MFCC_E_D_A_Z");
  p.sample_period = 50000;
  p.features = FeatureMatrix::Random(17, 39) * 100.0;
  write_htk_parameters(temp("x.mfc"), p);
  EXPECT_EQ(std::filesystem::file_size(temp("x.mfc")), 12u + 17u * 39u * 4u);
  const HtkParameters back = read_htk_parameters(temp("x.mfc"));
  EXPECT_EQ(back.kind, p.kind);
  EXPECT_EQ(back.sample_period, 50000);
  ASSERT_EQ(back.features.rows(), 17);
  ASSERT_EQ(back.features.cols(), 39);
  EXPECT_EQ(back.features, p.features.cast<float>().cast<double>());
}

TEST_F(HtkFileTest, ReadsCompressedAndChecksummedFiles) {
  // _C: 2 frames stored as 4 + 2 rows; A = [2, 4], B = [1, 0]; x = (short + B) / A. _K: 2 bytes after.
  const std::string bytes{
      "\x00\x00\x00\x06"
      "\x00\x01\x86\xa0"
      "\x00\x04"
      "\x14\x06"  // MFCC_C_K = 6 + 1024 + 4096
      "\x40\x00\x00\x00"
      "\x40\x80\x00\x00"  // A
      "\x3f\x80\x00\x00"
      "\x00\x00\x00\x00"  // B
      "\x00\x03"
      "\xff\xf8"  // (3 + 1) / 2, -8 / 4
      "\xff\xff"
      "\x00\x10"   // (-1 + 1) / 2, 16 / 4
      "\xab\xcd",  // CRC
      38};
  write_bytes("c.mfc", bytes);
  const HtkParameters p = read_htk_parameters(temp("c.mfc"));
  EXPECT_EQ(p.kind.to_string(), "MFCC");
  ASSERT_EQ(p.features.rows(), 2);
  ASSERT_EQ(p.features.cols(), 2);
  EXPECT_EQ(p.features(0, 0), 2.0);
  EXPECT_EQ(p.features(0, 1), -2.0);
  EXPECT_EQ(p.features(1, 0), 0.0);
  EXPECT_EQ(p.features(1, 1), 4.0);
}

TEST_F(HtkFileTest, BrokenFilesAreErrorsNamingTheFile) {
  std::ostringstream out;
  write_htk_parameters(out, small_file());
  const std::string good = out.str();
  const auto error_of = [&](const std::string& bytes) {
    write_bytes("bad.mfc", bytes);
    try {
      read_htk_parameters(temp("bad.mfc"));
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), temp("bad.mfc"));
      return std::string(e.what());
    }
    return std::string("(read)");
  };
  EXPECT_THAT(error_of(""), HasSubstr("ends inside the header"));
  EXPECT_THAT(error_of(good.substr(0, 10)), HasSubstr("ends inside the header"));
  EXPECT_THAT(error_of(good.substr(0, 20)), HasSubstr("truncated"));
  EXPECT_THAT(error_of(good + "xyz"), HasSubstr("inconsistent"));
  EXPECT_THAT(error_of(std::string(12, '\xff') + "data"), HasSubstr("not an HTK parameter file"));
  EXPECT_THAT(error_of("RIFF1234WAVEfmt data"), HasSubstr("not an HTK parameter file"));
}

TEST_F(HtkFileTest, RefusesToWriteCompressedKinds) {
  HtkParameters p = small_file();
  p.kind = ParameterKind::parse("MFCC_C");
  std::ostringstream out;
  EXPECT_THROW(write_htk_parameters(out, p), Error);
}

}  // namespace
}  // namespace lipmotion::audio
