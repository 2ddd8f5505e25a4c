// A visitor's microphone session without a socket: the embedded clip sent as the page sends it
// (10 ms blocks of 16-bit PCM at 16 kHz), the face frames it is answered with, and when, in
// audio time: each frame leaves once the recogniser's best path is --face-lag frames past it and
// the face stream's latency has passed, not when its phone ends, nearly always with the phone
// that voting over the written phones gives it (exactly, with a face lag of the recogniser's).
#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/speaker_locator.hpp"
#include "dynamics/motion_filter.hpp"
#include "media/audio_decoder.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/phone_set.hpp"
#include "serve/visitor.hpp"
#include "support/test_support.hpp"

namespace lipmotion::serve {
namespace {

struct SentFrame {
  std::int64_t index;
  phonetics::PhoneId phone;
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

constexpr std::size_t kBlock = 160;  // the page's worklet's block

std::string pcm_block(const std::vector<float>& samples, std::size_t at, std::size_t count) {
  std::string bytes(2 * count, '\0');
  for (std::size_t k = 0; k < count; ++k) {
    const auto value = static_cast<std::int16_t>(std::clamp(samples[at + k], -32768.0f, 32767.0f));
    std::memcpy(bytes.data() + 2 * k, &value, 2);
  }
  return bytes;
}

// A microphone session: `samples` sent 10 ms at a time (message k `lengths[k]` samples long
// where given), then stop; the frames, the phones and the face stream's latency the visitor sent
// back.
struct Session {
  std::vector<SentFrame> frames;
  std::vector<phonetics::PhoneInterval> phones;
  std::size_t face_latency = 0;
  double stopped_at = -1.0;
};

Session listen_to(const std::vector<float>& samples, VisitorLimits limits,
                  const std::vector<std::size_t>& lengths = {}) {
  limits.max_messages_per_second = 100000;  // the clip is sent faster than real time
  limits.message_burst = 100000;
  Session session;
  double audio_sent = 0.0;
  Visitor visitor(shipped_models(), limits, [&](Opcode opcode, std::string_view payload) {
    if (opcode == Opcode::binary && static_cast<std::uint8_t>(payload[0]) == kFaceFrame) {
      std::uint32_t index = 0;
      for (int b = 0; b < 4; ++b)
        index |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(payload[4 + b])) << (8 * b);
      session.frames.push_back({index, static_cast<phonetics::PhoneId>(static_cast<std::uint8_t>(payload[1])),
                                session.stopped_at >= 0 ? session.stopped_at : audio_sent});
    } else if (opcode == Opcode::text) {
      const nlohmann::json message = nlohmann::json::parse(payload);
      if (message["type"] == "phone")
        session.phones.push_back(
            {phonetics::parse_phone(message["phone"].get<std::string>()), message["start"], message["end"]});
      if (message["type"] == "hello") session.face_latency = message["face_latency_frames"];
      EXPECT_NE(message["type"], "error") << payload;
    }
    return true;
  });
  visitor.greet();
  EXPECT_FALSE(visitor.on_message({Opcode::text, R"({"type":"listen"})"}));
  for (std::size_t at = 0, k = 0;; ++k) {
    const std::size_t length = k < lengths.size() ? lengths[k] : kBlock;
    if (at + length > samples.size()) break;
    audio_sent = static_cast<double>(at + length) / kPageSampleRate;
    EXPECT_FALSE(visitor.on_message({Opcode::binary, pcm_block(samples, at, length)}));
    at += length;
  }
  session.stopped_at = audio_sent;
  EXPECT_FALSE(visitor.on_message({Opcode::text, R"({"type":"stop"})"}));
  for (std::size_t k = 0; k < session.frames.size(); ++k)
    EXPECT_EQ(session.frames[k].index, static_cast<std::int64_t>(k));
  return session;
}

// The clip twice: a pause between sentences and the phones after it.
std::vector<float> clip_twice(const std::string& id) {
  const media::AudioClip clip = media::decode_audio(testing::sample_video(id), kPageSampleRate);
  std::vector<float> samples = clip.samples;
  samples.insert(samples.end(), clip.samples.begin(), clip.samples.end());
  return samples;
}

// A frame needs its own 40 ms, the features' 65 ms and the page's block; then the face's lag
// behind the newest recognised frame (seconds of audio after the frame's start) ...
double own_release_delay(const VisitorLimits& limits) {
  return shipped_models().fps.frame_duration() + 0.065 + static_cast<double>(kBlock) / kPageSampleRate +
         limits.face_lag_frames * 0.01;
}

// ... and, for a phone the face stream rewrites from the ones after it, that stream's latency.
double longest_release_delay(const Session& session, const VisitorLimits& limits) {
  return own_release_delay(limits) + shipped_models().fps.frame_duration() * static_cast<double>(session.face_latency) +
         1e-9;
}

// The frames whose phone is not the one voting over the written phones gives them.
std::size_t revised_frames(const Session& session) {
  const std::vector<phonetics::PhoneId> labels =
      phonetics::label_frames(session.phones, shipped_models().fps, session.frames.size());
  std::size_t revised = 0;
  for (std::size_t k = 0; k < session.frames.size(); ++k) revised += session.frames[k].phone != labels[k];
  return revised;
}

TEST(ServeVisitor, LiveFramesLeaveSoonAfterTheirSound) {
  const VisitorLimits limits;
  const Session session = listen_to(clip_twice("bbie9s"), limits);
  ASSERT_GT(session.frames.size(), 140u);
  const FrameRate fps = shipped_models().fps;
  std::vector<double> delays;
  for (std::size_t k = 0; k < session.frames.size(); ++k)
    if (session.frames[k].audio_sent < session.stopped_at)
      delays.push_back(session.frames[k].audio_sent - fps.frame_time(static_cast<std::int64_t>(k)));
  // Waiting for whole phones, the median was higher by the phones' own length, and the worst by
  // the recogniser's lag.
  ASSERT_GT(delays.size(), 120u);
  std::sort(delays.begin(), delays.end());
  const double own = own_release_delay(limits);
  EXPECT_LE(delays.back(), longest_release_delay(session, limits));
  // The motion filter, in its live form, holds no frame for its future taps.
  ASSERT_NE(shipped_models().dynamics->motion_filter(), nullptr);
  EXPECT_GT(shipped_models().dynamics->motion_filter()->future(), 0);
  EXPECT_LE(delays[delays.size() / 2], own + 1e-9) << "median " << delays[delays.size() / 2] << " s";
  // The best path this close behind the voice is nearly always what the decided path says.
  EXPECT_LE(revised_frames(session), session.frames.size() / 50) << "of " << session.frames.size();
}

// The page sends a stretch its audio clock skipped as up to 2 s of silence in one message: the
// frames there leave when it arrives, every frame after it as soon as ever, and no frame is lost.
TEST(ServeVisitor, ASkippedStretchSentAsOneSilentMessageKeepsEveryFrame) {
  const VisitorLimits limits;
  const media::AudioClip clip = media::decode_audio(testing::sample_video("bbie9s"), kPageSampleRate);
  constexpr std::size_t kSilent = 32000;  // the worklet's longest silent message
  const std::size_t silence_at = 100 * kBlock;
  std::vector<float> samples(clip.samples.begin(), clip.samples.begin() + silence_at);
  samples.insert(samples.end(), kSilent, 0.0f);
  samples.insert(samples.end(), clip.samples.begin() + silence_at, clip.samples.end());
  std::vector<std::size_t> lengths(silence_at / kBlock, kBlock);
  lengths.push_back(kSilent);
  const Session session = listen_to(samples, limits, lengths);
  const FrameRate fps = shipped_models().fps;
  EXPECT_EQ(session.frames.size(), listen_to(samples, limits).frames.size()) << "as many as in 10 ms blocks";
  const double silence_end = static_cast<double>(silence_at + kSilent) / kPageSampleRate;
  std::size_t after = 0;
  for (std::size_t k = 0; k < session.frames.size(); ++k) {
    const double start = fps.frame_time(static_cast<std::int64_t>(k));
    if (start < silence_end || session.frames[k].audio_sent >= session.stopped_at) continue;
    ++after;
    EXPECT_LE(session.frames[k].audio_sent - start, longest_release_delay(session, limits)) << "frame " << k;
  }
  EXPECT_GT(after, 40u);
}

TEST(ServeVisitor, AFaceLagOfTheRecognisersLagGivesTheWrittenPhonesExactly) {
  VisitorLimits limits;
  limits.face_lag_frames = limits.recognizer_lag_frames;
  for (const std::string id : {"bbie9s", "lbbk6p"}) {
    const Session session = listen_to(clip_twice(id), limits);
    ASSERT_GT(session.frames.size(), 140u) << id;
    EXPECT_EQ(revised_frames(session), 0u) << id;
  }
  // With no lag at all the newest frame's best path is sometimes revised.
  limits.face_lag_frames = 0;
  const Session eager = listen_to(clip_twice("bbie9s"), limits);
  EXPECT_GT(revised_frames(eager), 0u);
}

}  // namespace
}  // namespace lipmotion::serve
