// One visitor's conversation with the page over its WebSocket (docs/SERVE.md, "The protocol"):
// a typed sentence spoken by eSpeak NG and sent back as sound and face frames, or the microphone's
// samples recognised live and answered with face frames. Messages from the page are JSON text
// ({"type":"say","text":…,"voice":…}, {"type":"listen"}, {"type":"stop"}) or, while listening,
// binary 16-bit little-endian PCM at 16 kHz. Messages to the page are JSON text (hello, speech,
// phone, done, error) and binary sound chunks (kind 1) and face frames (kind 2).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "align/streaming_recognizer.hpp"
#include "align/tasks.hpp"
#include "dynamics/live_frames.hpp"
#include "dynamics/model.hpp"
#include "media/stream_resampler.hpp"
#include "serve/websocket.hpp"
#include "synth/speech.hpp"

namespace lipmotion::serve {

// What every visitor shares, loaded once.
struct SpeakerModels {
  std::unique_ptr<dynamics::DynamicsModel> dynamics;
  align::LoadedModel aligner;
  FrameRate fps{25, 1};
  // Typed text's; the microphone's face uses the motion filter's live form (no future wait).
  dynamics::Generation generation = dynamics::Generation::motion_filtered;
  // How typed text is spoken: the speaker's phones as his face makes them (synth/face_phones.hpp),
  // in the voice each visitor picks.
  synth::SpeechOptions speech;
};

struct VisitorLimits {
  std::size_t max_text_characters = 300;  // a typed sentence
  double max_messages_per_second = 200;   // sustained (the microphone sends 100)
  double message_burst = 400;             // messages at once before the rate applies
  double max_listen_seconds = 600;        // one microphone session
  int recognizer_lag_frames = 10;         // the recogniser's decision lag (10 ms frames)
  // The face's phones: the recogniser's best path so far, this many 10 ms frames behind the
  // newest, where its path is not yet decided (at least the lag: the decided path only).
  int face_lag_frames = 1;
  void validate() const;  // UsageError
};

inline constexpr std::uint8_t kSoundChunk = 1;
inline constexpr std::uint8_t kFaceFrame = 2;
inline constexpr int kPageSampleRate = 16000;  // the microphone's samples as the page sends them

// A binary face frame: kind, phone id, two zero bytes, the frame's index (u32 LE), then the
// parameters as f32 LE.
std::string encode_face_frame(std::int64_t index, phonetics::PhoneId phone, const Eigen::VectorXd& frame);
// A binary sound chunk: kind, three zero bytes, the index of its first sample (u32 LE), then
// 16-bit LE samples at the rate the speech message gave.
std::string encode_sound_chunk(std::int64_t first_sample, std::span<const std::int16_t> samples);

class Visitor {
 public:
  // `send` writes one message to the visitor; false when the connection is gone.
  using Send = std::function<bool(Opcode, std::string_view)>;
  Visitor(const SpeakerModels& models, const VisitorLimits& limits, Send send);
  ~Visitor();

  // The greeting: frame rate, phone names, limits.
  void greet();
  // A message from the page. A violation (garbage, a message the page never sends, too many
  // messages) ends the connection with its reason; mistakes the visitor can fix (text too long,
  // an unknown voice) are answered with an error message and the connection stays.
  std::optional<ProtocolViolation> on_message(const WebSocketMessage& message);

 private:
  std::optional<ProtocolViolation> on_text(std::string_view text);
  std::optional<ProtocolViolation> on_samples(std::string_view bytes);
  bool within_rate();
  void say(const std::string& text, const std::string& voice);
  void start_listening();
  void stop_listening();
  void take_phones();
  // The part of `phone` after what the face stream has, up to `until`, into it.
  void feed_frames(phonetics::PhoneInterval phone, double until);
  dynamics::LiveFrames make_frames(dynamics::Generation generation);
  void send_ready_frames(dynamics::LiveFrames& frames);  // to the page, as they come
  void send_json(const std::string& json);
  void send_error(const std::string& message);

  const SpeakerModels& models_;
  const VisitorLimits limits_;
  Send send_;
  double tokens_;
  std::chrono::steady_clock::time_point last_refill_;
  // While listening.
  std::unique_ptr<align::StreamingRecognizer> recognizer_;
  std::unique_ptr<media::StreamResampler> resampler_;
  std::unique_ptr<dynamics::LiveFrames> frames_;
  std::vector<align::LivePhone> phones_;
  std::vector<phonetics::PhoneInterval> unwritten_;  // the decided path beyond the written phones
  double fed_until_ = 0.0;                           // the face stream has the phones up to here
  // The session's cost, reported in its done message: since when, and this thread's CPU time
  // spent recognising and making frames.
  std::chrono::steady_clock::time_point listening_since_;
  double recognising_cpu_seconds_ = 0.0;
  std::vector<float> samples_, resampled_;
  Eigen::VectorXd frame_;  // the frame being sent
};

}  // namespace lipmotion::serve
