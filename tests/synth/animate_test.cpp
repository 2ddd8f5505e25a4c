// synth::animate from recorded speech, its MP4 probed with the project's own decoders: a video
// stream of one frame per 1/fps of the audio, and the clip's sound at the clip's sample rate.
#include "synth/animate.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "face/blink_model.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

class AnimateFromAudio : public testing::TempDirTest {};

TEST_F(AnimateFromAudio, TheVideoHasAFrameForEachFramePeriodOfTheAudioAndItsSound) {
  const std::filesystem::path clip = testing::sample_video("bbie9s");
  const media::AudioClip original = media::decode_audio(clip, 44100);
  ASSERT_EQ(original.source_sample_rate, 44100);  // GRID's MP2 track

  for (const FrameRate fps : {FrameRate{25, 1}, FrameRate{30000, 1001}}) {
    AnimateOptions options;
    options.audio = clip;
    options.text = "bin blue in e nine soon";
    options.model = testing::shipped_model_file("dpds.json");
    options.aam = testing::shipped_model_file("face.aam");
    options.fps = fps;
    options.video_output = temp("clip.mp4");
    const AnimateReport report = animate(options);

    const double expected_frames = original.duration() * fps.value();
    EXPECT_NEAR(report.speech_seconds, original.duration(), 1e-9);
    EXPECT_EQ(report.frames, static_cast<std::size_t>(std::ceil(expected_frames)));
    std::int64_t frames = 0;
    media::VideoDecoder video(options.video_output);
    // Frame k at k / fps: the first at t = 0, the time of the audio's first sample.
    for (media::VideoFrame frame; video.next_frame(frame); ++frames)
      EXPECT_NEAR(frame.time, fps.frame_time(frames), 1e-3);
    EXPECT_NEAR(static_cast<double>(frames), expected_frames, 1.0) << fps.to_string();
    EXPECT_EQ(frames, static_cast<std::int64_t>(report.frames)) << "every track frame is in the MP4";

    const media::AudioClip sound = media::decode_audio(options.video_output, 44100);
    EXPECT_EQ(sound.source_sample_rate, 44100);  // the original rate, not the aligner's 16 kHz
    EXPECT_EQ(sound.source_channels, 1);
    EXPECT_NEAR(sound.duration(), original.duration(), 0.05);  // AAC frames of 1024 samples: priming and padding
  }
}

// Mean absolute difference over the top quarter of the frames (hair and backdrop, away from the
// mouth), frame by frame, of two videos of the same length.
double top_difference(const std::filesystem::path& a, const std::filesystem::path& b) {
  media::VideoDecoder first(a), second(b);
  media::VideoFrame x, y;
  double sum = 0, count = 0;
  while (first.next_frame(x)) {
    EXPECT_TRUE(second.next_frame(y));
    for (std::size_t i = 0; i < x.rgb.size() / 4; ++i) sum += std::abs(int(x.rgb[i]) - int(y.rgb[i]));
    count += double(x.rgb.size() / 4);
  }
  EXPECT_FALSE(second.next_frame(y));
  return sum / count;
}

TEST_F(AnimateFromAudio, TheHeadMovesAsTheSpeakersDidUnlessKeptStill) {
  AnimateOptions options;
  options.audio = testing::sample_video("bbie9s");
  options.alignment = testing::sample_dir() / "alignments" / "bbie9s.json";
  options.model = testing::shipped_model_file("dpds.json");
  options.aam = testing::shipped_model_file("face.aam");
  options.no_blinks = true;  // the head alone
  ASSERT_TRUE(std::filesystem::exists(testing::shipped_model_file("head_motion.json")));
  options.video_output = temp("moving.mp4");
  const std::size_t frames = animate(options).frames;
  options.still_head = true;
  options.video_output = temp("still.mp4");
  animate(options);
  // A face model without head motion beside it (made before there was any) keeps the head still.
  std::filesystem::create_directory(temp("old"));
  std::filesystem::copy_file(options.aam, temp("old") / "face.aam");
  options.aam = temp("old") / "face.aam";
  options.still_head = false;
  options.video_output = temp("old.mp4");
  animate(options);

  std::int64_t decoded = 0;
  media::VideoDecoder moving(temp("moving.mp4"));
  for (media::VideoFrame frame; moving.next_frame(frame);) ++decoded;
  EXPECT_EQ(decoded, static_cast<std::int64_t>(frames));
  EXPECT_GT(top_difference(temp("moving.mp4"), temp("still.mp4")), 1.0);
  EXPECT_LT(top_difference(temp("old.mp4"), temp("still.mp4")), 0.01);
}

// The frames of a video, decoded.
std::vector<std::vector<std::uint8_t>> frames_of(const std::filesystem::path& video) {
  std::vector<std::vector<std::uint8_t>> frames;
  media::VideoDecoder decoder(video);
  for (media::VideoFrame frame; decoder.next_frame(frame);) frames.push_back(frame.rgb);
  return frames;
}

TEST_F(AnimateFromAudio, TheEyesBlinkAsTheSpeakersDidUnlessTurnedOff) {
  namespace fs = std::filesystem;
  // The shipped blinks at a blink a second, so that the clip surely holds some; no head motion,
  // so that the eyes stay where the mean frame has them.
  face::BlinkModel blinks = face::BlinkModel::load(testing::shipped_model_file("blinks.json"));
  blinks.rate_per_minute = 60;
  for (const char* folder : {"blinking", "open"}) {
    fs::create_directory(temp(folder));
    fs::copy_file(testing::shipped_model_file("face.aam"), temp(folder) / "face.aam");
  }
  blinks.save(temp("blinking") / "blinks.json");

  AnimateOptions options;
  options.audio = testing::sample_video("bbie9s");
  options.alignment = testing::sample_dir() / "alignments" / "bbie9s.json";
  options.model = testing::shipped_model_file("dpds.json");
  options.video.crf = 0;  // lossless: a pixel differs only where the frames drawn differ
  options.aam = temp("blinking") / "face.aam";
  options.video_output = temp("blinking.mp4");
  animate(options);
  options.no_blinks = true;
  options.video_output = temp("no_blinks.mp4");
  animate(options);
  options.no_blinks = false;
  options.aam = temp("open") / "face.aam";
  options.video_output = temp("open.mp4");
  animate(options);

  const auto blinking = frames_of(temp("blinking.mp4")), open = frames_of(temp("open.mp4"));
  ASSERT_EQ(blinking.size(), open.size());
  EXPECT_EQ(frames_of(temp("no_blinks.mp4")), open) << "--no-blinks draws the frames of a speaker without blinks";
  // The patch's box, widened by the chroma subsampling's reach.
  constexpr int kMargin = 4;
  const int width = 360, x0 = blinks.x0 - kMargin, x1 = blinks.x0 + blinks.patch.width + kMargin;
  const int y0 = blinks.y0 - kMargin, y1 = blinks.y0 + blinks.patch.height + kMargin;
  std::size_t blinked = 0;
  for (std::size_t f = 0; f < open.size(); ++f) {
    double inside = 0;
    for (std::size_t i = 0; i < open[f].size(); ++i) {
      const int pixel = int(i / 3), x = pixel % width, y = pixel / width;
      const int d = std::abs(int(blinking[f][i]) - int(open[f][i]));
      if (x >= x0 && x < x1 && y >= y0 && y < y1)
        inside += d;
      else
        ASSERT_EQ(d, 0) << "frame " << f << " changed outside the eyes at " << x << "," << y;
    }
    blinked += inside / double((x1 - x0) * (y1 - y0) * 3) > 2.0;
  }
  EXPECT_GE(blinked, 2u) << "the eyes close in some frames";
  EXPECT_LT(blinked, open.size() / 2) << "and are open in most";
}

}  // namespace
}  // namespace lipmotion::synth
