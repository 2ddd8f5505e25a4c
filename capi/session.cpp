#include "capi/session.hpp"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "core/speaker_locator.hpp"
#include "export/mouth_calibration.hpp"
#include "synth/face_phones.hpp"

namespace lipmotion::capi {
namespace fs = std::filesystem;

namespace {

// A speaker without an aligner (one made from tracks alone) still takes text and phones.
std::optional<align::LoadedModel> aligner_of(const fs::path& folder) {
  fs::path file;
  try {
    file = speaker_model_file(folder, SpeakerModel::aligner);
  } catch (const Error&) {
    return std::nullopt;
  }
  return align::load_model(file);
}

}  // namespace

SpeakerModels::SpeakerModels(const fs::path& folder_path)
    : folder(folder_path),
      folder_text(folder_path.string()),
      face_file(speaker_model_file(folder_path, SpeakerModel::face)),
      face(face::AamModel::load(face_file)),
      calibration(exports::load_calibration_for(face, face_file)),
      dynamics(dynamics::load_model(speaker_model_file(folder_path, SpeakerModel::dynamics))),
      aligner(aligner_of(folder_path)) {
  if (face.parameter_count() != dynamics->dim())
    throw Error(fmt::format("the face model has {} parameters, the dynamics model generates {}", face.parameter_count(),
                            dynamics->dim()),
                folder);
  if (!dynamics->face_model_id().empty() && dynamics->face_model_id() != face.id())
    throw Error("the dynamics model was trained on tracks of another face model", folder);
}

// eSpeak NG's speech into the session: its samples kept, its phones (moved to follow the
// session's earlier speech) turned into frames.
class Session::SpeechToFrames final : public synth::SpeechSink {
 public:
  SpeechToFrames(Session& session, double offset) : session_(session), offset_(offset) {}
  void start(int sample_rate) override { session_.speech_sample_rate_ = sample_rate; }
  void audio(std::span<const std::int16_t> samples) override {
    session_.speech_samples_.insert(session_.speech_samples_.end(), samples.begin(), samples.end());
  }
  void phones(std::span<const phonetics::PhoneInterval> intervals) override {
    for (phonetics::PhoneInterval interval : intervals) {
      interval.start += offset_;
      interval.end += offset_;
      session_.add(interval);
    }
  }

 private:
  Session& session_;
  double offset_;
};

Session::Session(const SpeakerModels& speaker, const SessionOptions& options)
    : speaker_(speaker),
      options_(options),
      frames_(*speaker.dynamics, options.fps, options.generation),
      geometry_(speaker.face),
      shapes_(exports::ShapeSet::parse("GHX")),
      values_(speaker.dynamics->dim()),
      scratch_(speaker.dynamics->dim()) {
  pulled_.fps = options.fps;
  // Text speaks as `animate` speaks it: the speaker's phones as his face makes them.
  synth::speak_as_speaker(options_.speech, *speaker.dynamics, &speaker.calibration);
}

void Session::check_input(Input input) const {
  if (finished_) throw StateError("the input has ended (lipmotion_finish): open a new session");
  if (input_ != Input::none && input_ != input)
    throw StateError("a session takes one kind of input (text, phones or PCM): open a new session for another");
}

void Session::add(const phonetics::PhoneInterval& phone) {
  frames_.add(phone);
  input_end_ = std::max(input_end_, phone.end);
}

void Session::speak(const std::string& text) {
  check_input(Input::text);
  const double offset = input_end_;
  SpeechToFrames sink(*this, offset);
  const phonetics::Alignment alignment = synth::speak(text, options_.speech, sink);
  input_end_ = offset + alignment.duration;
  input_ = Input::text;
}

void Session::push_phones(std::span<const phonetics::PhoneInterval> phones) {
  check_input(Input::phones);
  for (const phonetics::PhoneInterval& phone : phones) add(phone);
  input_ = Input::phones;
}

void Session::push_pcm(std::span<const std::int16_t> samples, int sample_rate) {
  check_input(Input::pcm);
  if (!speaker_.aligner) throw Error("the speaker has no aligner: PCM input needs one", speaker_.folder);
  if (!recognizer_) {
    if (sample_rate < 8000 || sample_rate > 384000)
      throw UsageError(fmt::format("the PCM's sample rate must be 8000 to 384000 Hz, not {}", sample_rate));
    recognizer_ = std::make_unique<align::PcmRecognizer>(speaker_.aligner->model, speaker_.aligner->features,
                                                         align::StreamingRecognizerOptions{}, sample_rate);
    pcm_rate_ = sample_rate;
  } else if (sample_rate != pcm_rate_) {
    throw UsageError(fmt::format("the session's PCM is at {} Hz, not {}", pcm_rate_, sample_rate));
  }
  input_ = Input::pcm;
  recognizer_->push(samples, recognised_);
  add_recognised();
}

void Session::add_recognised() {
  for (const align::LivePhone& live : recognised_) add(live.phone);
  recognised_.clear();
}

void Session::finish() {
  if (finished_) throw StateError("the input has already ended");
  if (recognizer_) {
    recognizer_->finish(recognised_);
    add_recognised();
    input_end_ = std::max(input_end_, recognizer_->recognizer().audio_seconds());
  }
  frames_.finish();
  finished_ = true;
}

const Frame* Session::pull() {
  phonetics::PhoneId phone = phonetics::kNoPhone;
  if (!frames_.pop(phone, scratch_.data())) return nullptr;
  values_ = scratch_;
  frame_.index = static_cast<std::int64_t>(frames_.frames_out()) - 1;
  frame_.time = options_.fps.frame_time(frame_.index);
  frame_.phone_name = phonetics::phone_name(phone).data();
  frame_.parameters.assign(values_.data(), values_.data() + values_.size());
  const face::Points points = geometry_.image_points(values_, speaker_.face.mean_frame_pose);
  frame_.points.assign(points.data(), points.data() + points.size());
  const exports::MouthFrame mouth{phone, geometry_.measures(values_)};
  frame_.mouth_shape =
      exports::shape_letter(exports::choose_shapes({&mouth, 1}, speaker_.calibration, shapes_).front());
  frame_.visemes = exports::viseme_weights(mouth, speaker_.calibration);
  frame_.blendshapes = exports::blendshape_weights(mouth, speaker_.calibration);
  pulled_.phones.push_back(phone);
  pulled_values_.insert(pulled_values_.end(), values_.data(), values_.data() + values_.size());
  has_frame_ = true;
  return &frame_;
}

void Session::render(std::span<std::uint8_t> rgb) {
  if (!has_frame_) throw StateError("no frame to render: pull one first");
  const face::AamModel& face = speaker_.face;
  const std::size_t bytes = face.mean_frame.pixels.size();
  if (rgb.size() < bytes)
    throw UsageError(fmt::format("the image buffer holds {} bytes; a frame needs {} ({} x {} x 3)", rgb.size(), bytes,
                                 face.mean_frame.width, face.mean_frame.height));
  if (!renderer_) renderer_ = std::make_unique<face::FaceRenderer>(face);
  canvas_.width = face.mean_frame.width;
  canvas_.height = face.mean_frame.height;
  canvas_.pixels.assign(face.mean_frame.pixels.begin(), face.mean_frame.pixels.end());
  renderer_->draw(values_, face.mean_frame_pose, face.mean_gain, face.mean_bias, canvas_);
  std::memcpy(rgb.data(), canvas_.pixels.data(), bytes);
}

void Session::write_export(const exports::ExportRequest& request) const {
  if (pulled_.phones.empty()) throw StateError("no frames to export: pull them first");
  exports::ExportSession exported(request, speaker_.face_file, speaker_.folder, {});
  track::Track track;
  track.fps = pulled_.fps;
  track.phones = pulled_.phones;
  const auto dim = static_cast<Eigen::Index>(values_.size());
  track.features =
      Eigen::Map<const FeatureMatrix>(pulled_values_.data(), static_cast<Eigen::Index>(track.phones.size()), dim);
  const double pulled_end = track.fps.frame_time(static_cast<std::int64_t>(track.phones.size()));
  exported.write_generated(track, finished_ ? input_end_ : pulled_end, {});
}

}  // namespace lipmotion::capi
