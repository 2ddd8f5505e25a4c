#include "serve/visitor.hpp"

#include <algorithm>
#include <cstring>
#include <ctime>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/log.hpp"
#include "phonetics/phone_set.hpp"
#include "synth/speech.hpp"

namespace lipmotion::serve {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

void append_u32(std::string& out, std::uint32_t value) {
  for (int shift = 0; shift < 32; shift += 8) out += static_cast<char>((value >> shift) & 0xff);
}

ProtocolViolation not_understood(std::string reason) { return {CloseCode::unsupported, std::move(reason)}; }

double thread_cpu_seconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// eSpeak's sound and phones as they come, passed on to the page: the sound as it is, the phones
// through the frame stream.
class PageSpeechSink : public synth::SpeechSink {
 public:
  PageSpeechSink(const Visitor::Send& send, dynamics::LiveFrames& frames, std::function<void()> frames_added)
      : send_(send), frames_(frames), frames_added_(std::move(frames_added)) {}
  void start(int sample_rate) override { send_(Opcode::text, json{{"type", "speech"}, {"rate", sample_rate}}.dump()); }
  void audio(std::span<const std::int16_t> samples) override {
    send_(Opcode::binary, encode_sound_chunk(samples_sent_, samples));
    samples_sent_ += static_cast<std::int64_t>(samples.size());
  }
  void phones(std::span<const phonetics::PhoneInterval> intervals) override {
    for (const phonetics::PhoneInterval& phone : intervals) {
      send_(Opcode::text, json{{"type", "phone"},
                               {"phone", phonetics::phone_name(phone.phone)},
                               {"start", phone.start},
                               {"end", phone.end}}
                              .dump());
      frames_.add(phone);
    }
    frames_added_();
  }

 private:
  const Visitor::Send& send_;
  dynamics::LiveFrames& frames_;
  std::function<void()> frames_added_;
  std::int64_t samples_sent_ = 0;
};

// The microphone's face is drawn as soon as its phones are known: the motion filter in its live
// form, which does not wait for its future taps.
dynamics::Generation microphone_generation(dynamics::Generation typed) {
  return typed == dynamics::Generation::motion_filtered ? dynamics::Generation::live : typed;
}

}  // namespace

void VisitorLimits::validate() const {
  if (max_text_characters < 1 || max_text_characters > 100000)
    throw UsageError(fmt::format("--max-text {} is not between 1 and 100000 characters", max_text_characters));
  if (!(max_messages_per_second >= 1 && max_messages_per_second <= 100000))
    throw UsageError(
        fmt::format("--max-message-rate {} is not between 1 and 100000 a second", max_messages_per_second));
  if (recognizer_lag_frames < 1 || recognizer_lag_frames > 200)
    throw UsageError(fmt::format("--lag {} is not between 1 and 200 frames", recognizer_lag_frames));
  if (face_lag_frames < 0 || face_lag_frames > 200)
    throw UsageError(fmt::format("--face-lag {} is not between 0 and 200 frames", face_lag_frames));
}

std::string encode_face_frame(std::int64_t index, phonetics::PhoneId phone, const Eigen::VectorXd& frame) {
  std::string out;
  out.reserve(8 + 4 * static_cast<std::size_t>(frame.size()));
  out += static_cast<char>(kFaceFrame);
  out += static_cast<char>(phone);
  out += std::string(2, '\0');
  append_u32(out, static_cast<std::uint32_t>(index));
  for (const double value : frame) {
    const auto single = static_cast<float>(value);
    std::uint32_t bits = 0;
    std::memcpy(&bits, &single, sizeof bits);
    append_u32(out, bits);
  }
  return out;
}

std::string encode_sound_chunk(std::int64_t first_sample, std::span<const std::int16_t> samples) {
  std::string out;
  out.reserve(8 + 2 * samples.size());
  out += static_cast<char>(kSoundChunk);
  out += std::string(3, '\0');
  append_u32(out, static_cast<std::uint32_t>(first_sample));
  for (const std::int16_t sample : samples) {
    out += static_cast<char>(static_cast<std::uint16_t>(sample) & 0xff);
    out += static_cast<char>(static_cast<std::uint16_t>(sample) >> 8);
  }
  return out;
}

Visitor::Visitor(const SpeakerModels& models, const VisitorLimits& limits, Send send)
    : models_(models),
      limits_(limits),
      send_(std::move(send)),
      tokens_(limits.message_burst),
      last_refill_(Clock::now()) {}

Visitor::~Visitor() = default;

void Visitor::greet() {
  json names = json::array();
  for (const std::string_view name : phonetics::kPhoneNames) names.push_back(name);
  send_json(
      json{{"type", "hello"},
           {"fps", models_.fps.value()},
           {"parameters", models_.dynamics->dim()},
           {"phones", names},
           {"sample_rate", kPageSampleRate},
           {"face_latency_frames", models_.dynamics->stream(microphone_generation(models_.generation))->latency()},
           {"recognizer_lag_frames", limits_.recognizer_lag_frames},
           {"face_lag_frames", limits_.face_lag_frames},
           {"max_text_characters", limits_.max_text_characters},
           {"max_listen_seconds", limits_.max_listen_seconds}}
          .dump());
}

std::optional<ProtocolViolation> Visitor::on_message(const WebSocketMessage& message) {
  if (!within_rate())
    return ProtocolViolation{CloseCode::policy,
                             fmt::format("more than {:g} messages a second", limits_.max_messages_per_second)};
  switch (message.opcode) {
    case Opcode::text:
      return on_text(message.payload);
    case Opcode::binary:
      return on_samples(message.payload);
    default:
      return std::nullopt;  // ping, pong and close are the connection's
  }
}

bool Visitor::within_rate() {
  const Clock::time_point now = Clock::now();
  tokens_ = std::min(limits_.message_burst, tokens_ + std::chrono::duration<double>(now - last_refill_).count() *
                                                          limits_.max_messages_per_second);
  last_refill_ = now;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

std::optional<ProtocolViolation> Visitor::on_text(std::string_view text) {
  const json message = json::parse(text, nullptr, false);
  if (message.is_discarded() || !message.is_object() || !message.contains("type") || !message["type"].is_string())
    return not_understood("a text message that is not a JSON object with a type");
  const std::string type = message["type"];
  if (type == "say") {
    if (!message.contains("text") || !message["text"].is_string()) return not_understood("a say message without text");
    const std::string voice = message.value("voice", std::string("en-us"));
    say(message["text"], voice);
  } else if (type == "listen") {
    start_listening();
  } else if (type == "stop") {
    stop_listening();
  } else {
    return not_understood(fmt::format("a message of unknown type '{}'", type.substr(0, 40)));
  }
  return std::nullopt;
}

std::optional<ProtocolViolation> Visitor::on_samples(std::string_view bytes) {
  if (!recognizer_) return not_understood("sound before a listen message");
  if (bytes.size() % 2 != 0) return not_understood("sound that is not whole 16-bit samples");
  samples_.resize(bytes.size() / 2);
  for (std::size_t k = 0; k < samples_.size(); ++k)
    samples_[k] = static_cast<float>(static_cast<std::int16_t>(static_cast<std::uint8_t>(bytes[2 * k]) |
                                                               (static_cast<std::uint8_t>(bytes[2 * k + 1]) << 8)));
  std::span<const float> samples = samples_;
  const double cpu_before = thread_cpu_seconds();
  if (resampler_) {
    resampler_->convert(samples, resampled_);
    samples = resampled_;
  }
  recognizer_->push(samples, phones_);
  take_phones();
  recognising_cpu_seconds_ += thread_cpu_seconds() - cpu_before;
  if (recognizer_->audio_seconds() > limits_.max_listen_seconds) {
    stop_listening();
    send_error(fmt::format("Listening stops after {:g} s; press the microphone button again to go on.",
                           limits_.max_listen_seconds));
  }
  return std::nullopt;
}

void Visitor::say(const std::string& text, const std::string& voice) {
  if (recognizer_) return send_error("Stop the microphone before typing.");
  const std::size_t characters = static_cast<std::size_t>(
      std::count_if(text.begin(), text.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xc0) != 0x80; }));
  if (characters > limits_.max_text_characters)
    return send_error(fmt::format("The text has {} characters; at most {} are spoken at once.", characters,
                                  limits_.max_text_characters));
  synth::SpeechOptions options = models_.speech;
  options.voice = voice;
  try {
    options.validate();
    dynamics::LiveFrames frames = make_frames(models_.generation);
    PageSpeechSink sink(send_, frames, [&] { send_ready_frames(frames); });
    synth::speak(text, options, sink);
    frames.finish();
    send_ready_frames(frames);
    send_json(json{{"type", "done"}, {"frames", frames.frames_out()}}.dump());
  } catch (const std::exception& e) {
    send_error(describe(e));
  }
}

void Visitor::start_listening() {
  if (recognizer_) return;
  align::StreamingRecognizerOptions options;
  options.max_lag_frames = limits_.recognizer_lag_frames;
  recognizer_ = std::make_unique<align::StreamingRecognizer>(models_.aligner.model, models_.aligner.features, options);
  if (recognizer_->sample_rate() != kPageSampleRate)
    resampler_ = std::make_unique<media::StreamResampler>(kPageSampleRate, recognizer_->sample_rate());
  frames_ = std::make_unique<dynamics::LiveFrames>(make_frames(microphone_generation(models_.generation)));
  fed_until_ = 0.0;
  listening_since_ = Clock::now();
  recognising_cpu_seconds_ = 0.0;
  send_json(json{{"type", "listening"}, {"rate", kPageSampleRate}}.dump());
}

void Visitor::stop_listening() {
  if (!recognizer_) return;
  if (resampler_) {
    resampler_->flush(resampled_);
    recognizer_->push(resampled_, phones_);
  }
  recognizer_->finish(phones_);
  take_phones();
  frames_->finish();
  send_ready_frames(*frames_);
  send_json(json{{"type", "done"},
                 {"frames", frames_->frames_out()},
                 {"audio_seconds", recognizer_->audio_seconds()},
                 {"seconds", std::chrono::duration<double>(Clock::now() - listening_since_).count()},
                 {"cpu_seconds", recognising_cpu_seconds_}}
                .dump());
  frames_.reset();
  resampler_.reset();
  recognizer_.reset();
}

void Visitor::take_phones() {
  for (const align::LivePhone& live : phones_) {
    send_json(json{{"type", "phone"},
                   {"phone", phonetics::phone_name(live.phone.phone)},
                   {"start", live.phone.start},
                   {"end", live.phone.end},
                   {"decided_at", live.decided_at}}
                  .dump());
    feed_frames(live.phone, live.phone.end);
  }
  phones_.clear();
  // The face need not wait for a phone to end, nor for every path to agree: its frames go to the
  // face stream with the best path's phones face_lag_frames behind the newest, up to the last
  // whole face frame (so that every face frame's vote sees the phones it would see whole). What
  // the decided path later revises there stays as it was drawn.
  recognizer_->likely_unwritten(limits_.face_lag_frames, unwritten_);
  const double whole_frames_end =
      models_.fps.frame_time(models_.fps.frame_at(recognizer_->likely_seconds(limits_.face_lag_frames)));
  for (const phonetics::PhoneInterval& phone : unwritten_) feed_frames(phone, whole_frames_end);
  send_ready_frames(*frames_);
}

void Visitor::feed_frames(phonetics::PhoneInterval phone, double until) {
  phone.start = std::max(phone.start, fed_until_);
  phone.end = std::min(phone.end, until);
  if (!(phone.end > phone.start)) return;
  frames_->add(phone);
  fed_until_ = phone.end;
}

dynamics::LiveFrames Visitor::make_frames(dynamics::Generation generation) {
  frame_.resize(models_.dynamics->dim());
  return dynamics::LiveFrames(*models_.dynamics, models_.fps, generation);
}

void Visitor::send_ready_frames(dynamics::LiveFrames& frames) {
  for (phonetics::PhoneId phone = phonetics::kSilence; frames.pop(phone, frame_.data());)
    send_(Opcode::binary, encode_face_frame(static_cast<std::int64_t>(frames.frames_out()) - 1, phone, frame_));
}

void Visitor::send_json(const std::string& text) { send_(Opcode::text, text); }

void Visitor::send_error(const std::string& message) {
  send_json(json{{"type", "error"}, {"message", message}}.dump());
}

}  // namespace lipmotion::serve
