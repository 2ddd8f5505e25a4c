#include "audio/mfcc_options.hpp"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::audio {
namespace {
using ::testing::HasSubstr;

class MfccConfigTest : public testing::TempDirTest {
 protected:
  std::filesystem::path config(const std::string& text) {
    std::ofstream(temp("htk.cfg")) << text;
    return temp("htk.cfg");
  }
};

std::string usage_error(const MfccOptions& options) {
  try {
    options.validate();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(valid)";
}

TEST(ParameterKind, NamesAndHeaderCodes) {
  const ParameterKind kind = ParameterKind::parse("mfcc_0_d_a");
  EXPECT_EQ(kind.base, HtkBaseKind::mfcc);
  EXPECT_EQ(kind.code(), 6 + 8192 + 256 + 512);
  EXPECT_EQ(kind.to_string(), "MFCC_D_A_0");  // HTK's own order of the qualifiers
  EXPECT_EQ(ParameterKind::from_code(kind.code()), kind);
  EXPECT_EQ(ParameterKind::parse("MFCC_E_Z").code(), 6 + 64 + 2048);
  EXPECT_EQ(ParameterKind::parse("FBANK").code(), 7);
  EXPECT_EQ(ParameterKind::from_code(6 | 1024 | 4096).to_string(), "MFCC_C_K");
  EXPECT_THROW(ParameterKind::parse("MFCC_Q"), UsageError);
  EXPECT_THROW(ParameterKind::parse("NOISE_0"), UsageError);
  EXPECT_THROW(ParameterKind::from_code(40), Error);
}

TEST_F(MfccConfigTest, ReadsHtkConfigFiles) {
  MfccOptions options;
  read_htk_config(config("# a typical HTK config\n"
                         "SOURCEFORMAT = WAV\n"
                         "TARGETKIND = MFCC_E_D_A_Z   # 39 columns\n"
                         "HPARM: NUMCHANS = 24\n"
                         "hparm:numceps=10\n"
                         "  WINDOWSIZE = 200000.0\n"
                         "TARGETRATE = 50000\n"
                         "SOURCERATE = 1250\n"
                         "USEHAMMING = F\n"
                         "USEPOWER = TRUE\n"
                         "ZMEANSOURCE = T\n"
                         "ENORMALISE = T\n"
                         "ESCALE = 0.5\n"
                         "SILFLOOR = 30\n"
                         "LOFREQ = 64\n"
                         "HIFREQ = 3800\n"
                         "PREEMCOEF = 0.0\n"
                         "CEPLIFTER = 0\n"
                         "DELTAWINDOW = 3\n"
                         "ACCWINDOW = 1\n"
                         "RAWENERGY = F\n"),
                  options);
  EXPECT_EQ(options.target_kind.to_string(), "MFCC_E_D_A_Z");
  EXPECT_EQ(options.num_chans, 24);
  EXPECT_EQ(options.num_ceps, 10);
  EXPECT_EQ(options.sample_rate, 8000);
  EXPECT_EQ(options.window_samples(), 160);
  EXPECT_EQ(options.shift_samples(), 40);
  EXPECT_FALSE(options.use_hamming);
  EXPECT_TRUE(options.use_power);
  EXPECT_TRUE(options.zero_mean_source);
  EXPECT_TRUE(options.normalise_energy);
  EXPECT_FALSE(options.raw_energy);
  EXPECT_EQ(options.energy_scale, 0.5);
  EXPECT_EQ(options.silence_floor, 30);
  EXPECT_EQ(options.lo_freq, 64);
  EXPECT_EQ(options.hi_freq, 3800);
  EXPECT_EQ(options.preemphasis, 0.0);
  EXPECT_EQ(options.cep_lifter, 0);
  EXPECT_EQ(options.delta_window, 3);
  EXPECT_EQ(options.acc_window, 1);
  EXPECT_EQ(options.dimension(), 33);
  EXPECT_NO_THROW(options.validate());
}

TEST_F(MfccConfigTest, BadLinesNameTheFileAndLine) {
  MfccOptions options;
  try {
    read_htk_config(config("NUMCHANS = 20\nNUMCEPS = twelve\n"), options);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), temp("htk.cfg"));
    EXPECT_THAT(e.what(), HasSubstr("line 2: NUMCEPS must be an integer"));
  }
  EXPECT_THROW(read_htk_config(config("NUMCHANS 20\n"), options), Error);
  EXPECT_THROW(read_htk_config(config("USEPOWER = maybe\n"), options), Error);
  EXPECT_THROW(read_htk_config(temp("absent.cfg"), options), Error);
}

TEST(MfccOptions, DefaultsAreTheContracts) {
  const MfccOptions options;
  EXPECT_NO_THROW(options.validate());
  EXPECT_EQ(options.target_kind.to_string(), "MFCC_0");
  EXPECT_EQ(options.dimension(), 13);
  EXPECT_EQ(options.window_samples(), 400);
  EXPECT_EQ(options.shift_samples(), 160);
}

TEST(MfccOptions, DurationsAreTruncatedToWholeSamplesAsHtkDoes) {
  MfccOptions options;
  options.sample_rate = 44100;
  EXPECT_EQ(options.window_samples(), 1102);  // 1102.5
  EXPECT_EQ(options.shift_samples(), 441);
  options.sample_rate = 16000;
  options.window_size = 256250;  // 410 samples exactly, 409.99999... in floating point
  EXPECT_EQ(options.window_samples(), 410);
}

TEST(MfccOptions, AbsurdValuesAreRejectedByName) {
  const auto with = [](const char* name, const char* value) {
    MfccOptions options;
    options.set(name, value);
    return usage_error(options);
  };
  const struct {
    const char* name;
    const char* value;
    const char* message;
  } cases[] = {
      {"NUMCHANS", "0", "NUMCHANS"},
      {"NUMCEPS", "26", "NUMCEPS"},
      {"TARGETRATE", "0", "TARGETRATE"},
      {"TARGETRATE", "1", "less than one sample"},
      {"WINDOWSIZE", "-5", "WINDOWSIZE"},
      {"PREEMCOEF", "1.5", "PREEMCOEF"},
      {"HIFREQ", "9000", "HIFREQ"},
      {"LOFREQ", "8000", "LOFREQ"},
      {"DELTAWINDOW", "0", "DELTAWINDOW"},
      {"TARGETKIND", "MFCC_A", "_A needs _D"},
      {"TARGETKIND", "FBANK", "TARGETKIND must be MFCC"},
      {"TARGETKIND", "MFCC_C", "only the qualifiers"},
  };
  for (const auto& c : cases) EXPECT_THAT(with(c.name, c.value), HasSubstr(c.message)) << c.name << " = " << c.value;
  MfccOptions options;
  options.sample_rate = 0;
  EXPECT_THAT(usage_error(options), HasSubstr("sample rate"));
  EXPECT_THROW(options.set("SOURCERATE", "-625"), UsageError);
  EXPECT_THROW(options.set("NUMCHANS", "2.5"), UsageError);
  EXPECT_FALSE(options.set("SOURCEFORMAT", "WAV"));
}

}  // namespace
}  // namespace lipmotion::audio
