// A visitor's microphone session without a socket: the embedded clip sent as the page sends it
// (20 ms blocks of 16-bit PCM at 16 kHz), the face frames it is answered with, and when, in
// audio time: each frame leaves as soon as the recogniser's path is decided through it and the
// face stream's latency has passed, not when its phone ends, with the phones that the whole
// phones sent to the page give it.
#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/speaker_locator.hpp"
#include "media/audio_decoder.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/phone_set.hpp"
#include "serve/visitor.hpp"
#include "support/test_support.hpp"

namespace lipmotion::serve {
namespace {

struct SentFrame {
  std::int64_t index;
  PhoneId phone;
  double audio_sent;  // seconds of audio the visitor had been sent when the frame left
};

const SpeakerModels& shipped_models() {
  static const SpeakerModels models = [] {
    const std::filesystem::path speaker = testing::shipped_model_file("aligner.hmm").parent_path();
    SpeakerModels loaded;
    loaded.dynamics = dynamics::load_model(resolve_model({}, speaker, SpeakerModel::dynamics));
    loaded.aligner = align::load_model(resolve_model({}, speaker, SpeakerModel::aligner));
    loaded.fps = loaded.dynamics->fps();
    return loaded;
  }();
  return models;
}

std::string pcm_block(const std::vector<float>& samples, std::size_t at, std::size_t count) {
  std::string bytes(2 * count, '\0');
  for (std::size_t k = 0; k < count; ++k) {
    const auto value = static_cast<std::int16_t>(std::clamp(samples[at + k], -32768.0f, 32767.0f));
    std::memcpy(bytes.data() + 2 * k, &value, 2);
  }
  return bytes;
}

TEST(ServeVisitor, LiveFramesLeaveAsTheirPathIsDecidedWithTheWholePhonesLabels) {
  const SpeakerModels& models = shipped_models();
  VisitorLimits limits;
  limits.max_messages_per_second = 100000;  // the clip is sent faster than real time
  limits.message_burst = 100000;
  double audio_sent = 0.0, stopped_at = -1.0;
  std::vector<SentFrame> frames;
  std::vector<PhoneInterval> phones;
  std::size_t face_latency = 0;
  Visitor visitor(models, limits, [&](Opcode opcode, std::string_view payload) {
    if (opcode == Opcode::binary && static_cast<std::uint8_t>(payload[0]) == kFaceFrame) {
      std::uint32_t index = 0;
      for (int b = 0; b < 4; ++b) index |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(payload[4 + b])) << (8 * b);
      frames.push_back({index, static_cast<PhoneId>(static_cast<std::uint8_t>(payload[1])), stopped_at >= 0 ? stopped_at : audio_sent});
    } else if (opcode == Opcode::text) {
      const nlohmann::json message = nlohmann::json::parse(payload);
      if (message["type"] == "phone") phones.push_back({parse_phone(message["phone"].get<std::string>()), message["start"], message["end"]});
      if (message["type"] == "hello") face_latency = message["face_latency_frames"];
      EXPECT_NE(message["type"], "error") << payload;
    }
    return true;
  });
  visitor.greet();
  ASSERT_FALSE(visitor.on_message({Opcode::text, R"({"type":"listen"})"}));
  // The clip twice: a pause between sentences and the phones after it.
  const AudioClip clip = decode_audio(testing::sample_video("bbie9s"), kPageSampleRate);
  std::vector<float> samples = clip.samples;
  samples.insert(samples.end(), clip.samples.begin(), clip.samples.end());
  for (std::size_t at = 0; at + 320 <= samples.size(); at += 320) {
    audio_sent = static_cast<double>(at + 320) / kPageSampleRate;
    ASSERT_FALSE(visitor.on_message({Opcode::binary, pcm_block(samples, at, 320)}));
  }
  stopped_at = audio_sent;
  ASSERT_FALSE(visitor.on_message({Opcode::text, R"({"type":"stop"})"}));

  // Every frame, in order, with the phone that voting over the whole phones gives it.
  const FrameRate fps = models.fps;
  ASSERT_GT(frames.size(), 140u);
  const std::vector<PhoneId> labels = label_frames(phones, fps, frames.size());
  std::vector<double> delays;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_EQ(frames[k].index, static_cast<std::int64_t>(k));
    EXPECT_EQ(frames[k].phone, labels[k]) << "frame " << k;
    if (frames[k].audio_sent < stopped_at) delays.push_back(frames[k].audio_sent - fps.frame_time(static_cast<std::int64_t>(k)));
  }
  // A frame needs its own 40 ms, the features' 65 ms and the page's 20 ms block; then the
  // recogniser's path to converge (at most its lag) and, for a phone the face stream rewrites
  // from the ones after it, that stream's latency. Waiting for whole phones, the median was
  // higher by the phones' own length.
  ASSERT_GT(delays.size(), 120u);
  std::sort(delays.begin(), delays.end());
  const double own = fps.frame_duration() + 0.065 + 0.02;
  EXPECT_LE(delays.back(), own + fps.frame_duration() * static_cast<double>(face_latency) + limits.recognizer_lag_frames * 0.01 + 1e-9);
  EXPECT_LE(delays[delays.size() / 2], own + 0.03 + 1e-9) << "median " << delays[delays.size() / 2] << " s";
}

}  // namespace
}  // namespace lipmotion::serve
