// The C interface called as a C program would: statuses and messages for every kind of misuse,
// and frames, images and exports for phones and text, against the source tree's speaker.
#include <lipmotion/lipmotion.h>

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;

class CApiTest : public TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    ASSERT_EQ(lipmotion_speaker_open((source_dir() / "models" / "grid_s1").c_str(), &speaker_), LIPMOTION_OK)
        << lipmotion_last_error();
    ASSERT_EQ(lipmotion_session_open(speaker_, nullptr, &session_), LIPMOTION_OK) << lipmotion_last_error();
  }
  void TearDown() override {
    lipmotion_session_close(session_);
    lipmotion_speaker_close(speaker_);
    TempDirTest::TearDown();
  }
  // Every ready frame's JawOpen, and the number of frames.
  std::vector<double> pull_jaw_open() {
    std::vector<double> jaw;
    lipmotion_frame frame{};
    int ready = 0;
    while (lipmotion_pull_frame(session_, &frame, &ready) == LIPMOTION_OK && ready == 1) {
      EXPECT_EQ(frame.index, static_cast<std::int64_t>(jaw.size()));
      EXPECT_EQ(frame.parameter_count, lipmotion_speaker_parameter_count(speaker_));
      EXPECT_EQ(frame.point_count, lipmotion_speaker_point_count(speaker_));
      double visemes = 0;
      for (int i = 0; i < LIPMOTION_VISEME_COUNT; ++i) visemes += frame.visemes[i];
      EXPECT_NEAR(visemes, 1.0, 1e-9);
      jaw.push_back(frame.blendshapes[17]);
    }
    return jaw;
  }
  lipmotion_speaker* speaker_ = nullptr;
  lipmotion_session* session_ = nullptr;
};

const std::vector<lipmotion_phone> kBinBlue = {{0.0, 0.3, "SIL"},  {0.3, 0.38, "B"},  {0.38, 0.5, "IH"},
                                               {0.5, 0.6, "N"},    {0.6, 0.68, "B"},  {0.68, 0.76, "L"},
                                               {0.76, 0.95, "UW"}, {0.95, 1.4, "SIL"}};

TEST_F(CApiTest, PhonesBecomeOneFramePerFrameIntervalWithAMovingMouth) {
  ASSERT_STREQ(lipmotion_blendshape_name(17), "JawOpen");
  ASSERT_EQ(lipmotion_push_phones(session_, kBinBlue.data(), kBinBlue.size()), LIPMOTION_OK) << lipmotion_last_error();
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK) << lipmotion_last_error();
  const std::vector<double> jaw = pull_jaw_open();
  ASSERT_EQ(jaw.size(), 35u);  // 1.4 s at 25 fps
  const auto [low, high] = std::minmax_element(jaw.begin(), jaw.end());
  EXPECT_GT(*high - *low, 0.2) << "the jaw opens for IH and UW and closes for B";
}

TEST_F(CApiTest, TextIsSpokenAndItsSamplesKept) {
  ASSERT_EQ(lipmotion_speak(session_, "bin blue at f two now"), LIPMOTION_OK) << lipmotion_last_error();
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK);
  const std::vector<double> jaw = pull_jaw_open();
  const int16_t* samples = nullptr;
  int rate = 0;
  const size_t count = lipmotion_speech_audio(session_, &samples, &rate);
  ASSERT_GT(rate, 0);
  ASSERT_NE(samples, nullptr);
  const double seconds = static_cast<double>(count) / rate;
  EXPECT_NEAR(static_cast<double>(jaw.size()), seconds * 25, 1.5);
  const auto [low, high] = std::minmax_element(jaw.begin(), jaw.end());
  EXPECT_GT(*high - *low, 0.2);
}

TEST_F(CApiTest, AFrameIsRenderedOverTheSpeakersOwnVideoFrame) {
  ASSERT_EQ(lipmotion_push_phones(session_, kBinBlue.data(), kBinBlue.size()), LIPMOTION_OK);
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK);
  int width = 0, height = 0;
  lipmotion_speaker_image_size(speaker_, &width, &height);
  ASSERT_GT(width, 0);
  std::vector<uint8_t> image(static_cast<size_t>(width) * height * 3), other(image.size());
  EXPECT_EQ(lipmotion_render_frame(session_, image.data(), image.size()), LIPMOTION_ERROR_STATE);
  lipmotion_frame frame{};
  int ready = 0;
  for (int i = 0; i < 10; ++i) ASSERT_EQ(lipmotion_pull_frame(session_, &frame, &ready), LIPMOTION_OK);
  ASSERT_EQ(lipmotion_render_frame(session_, image.data(), image.size()), LIPMOTION_OK) << lipmotion_last_error();
  EXPECT_EQ(lipmotion_render_frame(session_, image.data(), image.size() - 1), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_NE(std::string(lipmotion_last_error()).find("bytes"), std::string::npos) << lipmotion_last_error();
  for (int i = 0; i < 8; ++i) ASSERT_EQ(lipmotion_pull_frame(session_, &frame, &ready), LIPMOTION_OK);  // into "UW"
  ASSERT_EQ(lipmotion_render_frame(session_, other.data(), other.size()), LIPMOTION_OK);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < image.size(); ++i) differing += image[i] != other[i];
  EXPECT_GT(differing, 100u) << "another mouth, other pixels";
  EXPECT_LT(differing, image.size() / 4) << "the same frame around the face";
}

TEST_F(CApiTest, ExportsAreWrittenInTheCommandsFormats) {
  ASSERT_EQ(lipmotion_export(session_, LIPMOTION_EXPORT_CUES, temp("cues.tsv").c_str()), LIPMOTION_ERROR_STATE);
  ASSERT_EQ(lipmotion_push_phones(session_, kBinBlue.data(), kBinBlue.size()), LIPMOTION_OK);
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK);
  EXPECT_EQ(pull_jaw_open().size(), 35u);
  ASSERT_EQ(lipmotion_export(session_, LIPMOTION_EXPORT_CUES, temp("cues.tsv").c_str()), LIPMOTION_OK)
      << lipmotion_last_error();
  const std::string cues = file_contents(temp("cues.tsv"));
  EXPECT_EQ(cues.rfind("0.00\tX\n", 0), 0u) << cues;
  EXPECT_NE(cues.find("\tA\n"), std::string::npos) << "the B closures show as A: " << cues;
  EXPECT_NE(cues.find("1.40\tX"), std::string::npos) << "the cues end with the input: " << cues;
  ASSERT_EQ(lipmotion_export(session_, LIPMOTION_EXPORT_BLENDSHAPES, temp("b.csv").c_str()), LIPMOTION_OK);
  EXPECT_NE(file_contents(temp("b.csv")).find("JawOpen"), std::string::npos);
  EXPECT_EQ(lipmotion_export(session_, LIPMOTION_EXPORT_VISEMES, temp("v.xyz").c_str()), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_FALSE(fs::exists(temp("v.xyz")));
}

TEST_F(CApiTest, MisuseGivesItsStatusAndAMessage) {
  EXPECT_EQ(lipmotion_speak(nullptr, "x"), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_NE(std::string(lipmotion_last_error()).find("NULL"), std::string::npos);
  const lipmotion_phone unknown{0.0, 0.5, "QQ"};
  EXPECT_EQ(lipmotion_push_phones(session_, &unknown, 1), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_NE(std::string(lipmotion_last_error()).find("QQ"), std::string::npos);
  ASSERT_EQ(lipmotion_push_phones(session_, kBinBlue.data(), 2), LIPMOTION_OK) << lipmotion_last_error();
  const lipmotion_phone backwards{0.2, 0.3, "AA"};
  EXPECT_EQ(lipmotion_push_phones(session_, &backwards, 1), LIPMOTION_ERROR_FAILED);
  EXPECT_NE(std::string(lipmotion_last_error()).find("0.2"), std::string::npos) << lipmotion_last_error();
  const int16_t silence[160] = {};
  EXPECT_EQ(lipmotion_push_pcm(session_, silence, 160, 16000), LIPMOTION_ERROR_STATE) << "phones, then PCM";
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK);
  EXPECT_EQ(lipmotion_finish(session_), LIPMOTION_ERROR_STATE);
  EXPECT_EQ(lipmotion_push_phones(session_, kBinBlue.data(), 1), LIPMOTION_ERROR_STATE);

  lipmotion_speaker* missing = reinterpret_cast<lipmotion_speaker*>(1);
  EXPECT_EQ(lipmotion_speaker_open(temp("nowhere").c_str(), &missing), LIPMOTION_ERROR_FAILED);
  EXPECT_EQ(missing, nullptr);
  EXPECT_NE(std::string(lipmotion_last_error()).find("nowhere"), std::string::npos) << lipmotion_last_error();
  lipmotion_session_options options;
  lipmotion_session_options_init(&options);
  options.fps_numerator = 0;
  lipmotion_session* session = nullptr;
  EXPECT_EQ(lipmotion_session_open(speaker_, &options, &session), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_EQ(session, nullptr);
  lipmotion_session_options_init(&options);
  options.speech_rate = 5000;
  EXPECT_EQ(lipmotion_session_open(speaker_, &options, &session), LIPMOTION_ERROR_ARGUMENT);
  EXPECT_EQ(lipmotion_viseme_name(15), nullptr);
}

TEST_F(CApiTest, PcmOfSilenceGivesSilentFrames) {
  const std::vector<int16_t> silence(16000, 0);  // 1 s
  for (std::size_t first = 0; first < silence.size(); first += 320)
    ASSERT_EQ(lipmotion_push_pcm(session_, silence.data() + first, 320, 16000), LIPMOTION_OK) << lipmotion_last_error();
  EXPECT_EQ(lipmotion_push_pcm(session_, silence.data(), 320, 22050), LIPMOTION_ERROR_ARGUMENT)
      << "one rate per session";
  ASSERT_EQ(lipmotion_finish(session_), LIPMOTION_OK);
  lipmotion_frame frame{};
  int ready = 0, frames = 0;
  while (lipmotion_pull_frame(session_, &frame, &ready) == LIPMOTION_OK && ready == 1) {
    EXPECT_STREQ(frame.phone, "SIL");
    EXPECT_EQ(frame.mouth_shape, 'X');
    ++frames;
  }
  EXPECT_EQ(frames, 25);
}

}  // namespace
}  // namespace lipmotion::testing
