// What the C interface's handles hold: a speaker's models, loaded once and read by every session
// on it, and a session turning one input (text, phones or PCM) into frames with everything the
// header's lipmotion_frame carries.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "align/listen.hpp"
#include "align/tasks.hpp"
#include "core/error.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/live_frames.hpp"
#include "dynamics/model.hpp"
#include "export/exports.hpp"
#include "export/face_geometry.hpp"
#include "export/mouth_mapping.hpp"
#include "face/aam_model.hpp"
#include "face/render.hpp"
#include "synth/speech.hpp"

namespace lipmotion::capi {

// A call that the session's state does not allow (LIPMOTION_ERROR_STATE).
class StateError : public Error {
 public:
  using Error::Error;
};

// Read-only once made: sessions on several threads share it.
struct SpeakerModels {
  explicit SpeakerModels(const std::filesystem::path& folder);
  std::filesystem::path folder;
  std::string folder_text;
  std::filesystem::path face_file;
  face::AamModel face;
  exports::MouthCalibration calibration;
  std::unique_ptr<dynamics::DynamicsModel> dynamics;
  std::optional<align::LoadedModel> aligner;  // when the speaker has one (PCM input)
};

struct SessionOptions {
  FrameRate fps{25, 1};
  dynamics::Generation generation = dynamics::Generation::motion_filtered;
  synth::SpeechOptions speech;
};

// The frame last pulled, in the forms the C frame points into.
struct Frame {
  std::int64_t index = 0;
  double time = 0;
  const char* phone_name = "";
  std::vector<double> parameters;
  std::vector<double> points;  // x0 y0 x1 y1 …
  char mouth_shape = 'X';
  exports::VisemeWeights visemes{};
  exports::BlendshapeWeights blendshapes{};
};

class Session {
 public:
  Session(const SpeakerModels& speaker, const SessionOptions& options);
  void speak(const std::string& text);
  void push_phones(std::span<const phonetics::PhoneInterval> phones);
  void push_pcm(std::span<const std::int16_t> samples, int sample_rate);
  void finish();
  // The next ready frame, or nullptr; valid until the next call.
  const Frame* pull();
  void render(std::span<std::uint8_t> rgb);
  void write_export(const exports::ExportRequest& request) const;

  const std::vector<std::int16_t>& speech_samples() const { return speech_samples_; }
  int speech_sample_rate() const { return speech_sample_rate_; }

 private:
  enum class Input { none, text, phones, pcm };
  // StateError when the session has ended or has another kind of input; the first call that
  // succeeds sets the kind.
  void check_input(Input input) const;
  void add(const phonetics::PhoneInterval& phone);
  void add_recognised();
  class SpeechToFrames;

  const SpeakerModels& speaker_;
  SessionOptions options_;
  dynamics::LiveFrames frames_;
  exports::FaceGeometry geometry_;
  exports::ShapeSet shapes_;
  Input input_ = Input::none;
  bool finished_ = false;
  double input_end_ = 0;  // seconds: where the input so far ends
  std::vector<std::int16_t> speech_samples_;
  int speech_sample_rate_ = 0;
  std::unique_ptr<align::PcmRecognizer> recognizer_;
  int pcm_rate_ = 0;
  std::vector<align::LivePhone> recognised_;
  Frame frame_;
  bool has_frame_ = false;
  Eigen::VectorXd values_;   // the last pulled frame's parameters
  Eigen::VectorXd scratch_;  // the next frame's, as the stream writes them
  track::Track pulled_;      // every frame pulled, for the exports
  std::vector<double> pulled_values_;
  std::unique_ptr<face::FaceRenderer> renderer_;
  face::RgbImage canvas_;
};

}  // namespace lipmotion::capi
