// synth::animate from recorded speech, its MP4 probed with the project's own decoders: a video
// stream of one frame per 1/fps of the audio, and the clip's sound at the clip's sample rate.
#include "synth/animate.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

class AnimateFromAudio : public testing::TempDirTest {};

TEST_F(AnimateFromAudio, TheVideoHasAFrameForEachFramePeriodOfTheAudioAndItsSound) {
  const std::filesystem::path clip = testing::sample_video("bbie9s");
  const AudioClip original = decode_audio(clip, 44100);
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
    VideoDecoder video(options.video_output);
    // Frame k at k / fps: the first at t = 0, the time of the audio's first sample.
    for (VideoFrame frame; video.next_frame(frame); ++frames) EXPECT_NEAR(frame.time, fps.frame_time(frames), 1e-3);
    EXPECT_NEAR(static_cast<double>(frames), expected_frames, 1.0) << fps.to_string();

    const AudioClip sound = decode_audio(options.video_output, 44100);
    EXPECT_EQ(sound.source_sample_rate, 44100);  // the original rate, not the aligner's 16 kHz
    EXPECT_EQ(sound.source_channels, 1);
    EXPECT_NEAR(sound.duration(), original.duration(), 0.05);  // AAC frames of 1024 samples: priming and padding
  }
}

}  // namespace
}  // namespace lipmotion::synth
