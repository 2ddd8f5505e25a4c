#include "synth/animate.hpp"

#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "dynamics/frame_voter.hpp"
#include "dynamics/model.hpp"
#include "face/aam_model.hpp"
#include "face/render.hpp"
#include "phonetics/label_io.hpp"
#include "phonetics/track_io.hpp"
#include "synth/say.hpp"
#include "synth/wav_file.hpp"

namespace lipmotion::synth {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

fs::path model_or_default(const fs::path& given, const fs::path& fallback, const char* option) {
  if (!given.empty()) return given;
  if (!fs::exists(fallback))
    throw UsageError(fmt::format("no {} given, and the shipped one is not there", option), fallback);
  return fallback;
}

// Speech in, face frames out as soon as the model can give them: eSpeak's final phone
// intervals are voted into frames (CONTRACT §5), each frame's phone goes into the model's
// stream, and whatever frames the stream releases are kept (and written to the track file).
class FaceFrameSink final : public SpeechSink {
 public:
  // `flush`: the stream to flush after every row (standard output, for a live consumer).
  FaceFrameSink(const dynamics::DynamicsModel& model, FrameRate fps, TrackWriter* writer, std::ostream* flush,
                Clock::time_point start)
      : voter_(fps), stream_(model.stream()), writer_(writer), flush_(flush), frame_(model.dim()), start_(start) {
    track_.fps = fps;
  }

  void start(int sample_rate) override { sample_rate_ = sample_rate; }
  void audio(std::span<const std::int16_t> samples) override { samples_.insert(samples_.end(), samples.begin(), samples.end()); }
  void phones(std::span<const PhoneInterval> intervals) override {
    for (const PhoneInterval& interval : intervals) voter_.add(interval, completed_);
    drain();
  }

  // No more speech: the last frames.
  void finish() {
    voter_.finish(completed_);
    drain();
    stream_->finish();
    pop_ready();
  }

  int sample_rate() const { return sample_rate_; }
  const std::vector<std::int16_t>& samples() const { return samples_; }
  Track take_track(Eigen::Index dim) {
    track_.features.resize(static_cast<Eigen::Index>(track_.phones.size()), dim);
    for (std::size_t f = 0; f < track_.phones.size(); ++f)
      track_.features.row(static_cast<Eigen::Index>(f)) =
          Eigen::Map<const Eigen::RowVectorXd>(rows_.data() + f * static_cast<std::size_t>(dim), dim);
    return std::move(track_);
  }
  std::optional<double> first_frame_seconds() const { return first_frame_; }

 private:
  void drain() {
    for (const PhoneId phone : completed_) {
      // eSpeak's phones cover the speech without gaps, so every frame has one.
      if (phone == kNoPhone) throw Error(fmt::format("internal: frame {} of the speech has no phone", pushed_));
      stream_->push(phone);
      waiting_.push_back(phone);
      ++pushed_;
      pop_ready();
    }
    completed_.clear();
  }
  void pop_ready() {
    while (stream_->pop(frame_.data())) {
      if (!first_frame_) first_frame_ = seconds_since(start_);
      const PhoneId phone = waiting_[track_.phones.size()];
      if (writer_ != nullptr) writer_->write(track_.phones.size(), phone, frame_.data());
      if (flush_ != nullptr) flush_->flush();
      track_.phones.push_back(phone);
      rows_.insert(rows_.end(), frame_.data(), frame_.data() + frame_.size());
    }
  }

  dynamics::FrameVoter voter_;
  std::unique_ptr<dynamics::FrameStream> stream_;
  TrackWriter* writer_;
  std::ostream* flush_;
  Eigen::VectorXd frame_;
  Clock::time_point start_;
  std::vector<PhoneId> completed_;
  std::vector<PhoneId> waiting_;  // every frame's phone, in order
  std::size_t pushed_ = 0;
  std::vector<double> rows_;
  Track track_;
  int sample_rate_ = 0;
  std::vector<std::int16_t> samples_;
  std::optional<double> first_frame_;
};

// Each frame's face over the model's mean frame, at its mean pose and lighting, with the speech.
void write_video(VideoWriter& writer, const face::AamModel& aam, const Track& track,
                 const std::vector<std::int16_t>& samples, int sample_rate) {
  writer.set_audio(std::vector<float>(samples.begin(), samples.end()), sample_rate);
  face::FaceRenderer renderer(aam);
  face::RgbImage canvas = aam.mean_frame;
  Eigen::VectorXd parameters(track.dim());
  for (Eigen::Index f = 0; f < static_cast<Eigen::Index>(track.frames()); ++f) {
    canvas.pixels = aam.mean_frame.pixels;
    parameters = track.features.row(f).transpose();
    renderer.draw(parameters, aam.mean_frame_pose, aam.mean_gain, aam.mean_bias, canvas);
    writer.write_frame(canvas.pixels.data(), std::ptrdiff_t(canvas.width) * 3);
  }
  writer.finish();
}

}  // namespace

fs::path default_dynamics_model_path() { return "models/grid_s1/dpds.json"; }
fs::path default_face_model_path() { return "models/grid_s1/face.aam"; }

void AnimateOptions::validate() const {
  if (!text.empty() && !text_file.empty()) throw UsageError("give --text or --text-file, not both");
  if (trim(text).empty() && text_file.empty()) throw UsageError("no text to speak (give --text \"…\" or --text-file FILE)");
  if (video_output.empty() && track_output.empty() && alignment_output.empty() && audio_output.empty())
    throw UsageError("no output given (-o OUT.mp4, --track-out, --alignment-out or --audio-out)");
  if (fps.num <= 0 || fps.den <= 0 || fps.value() > 1000.0) throw UsageError("--fps must be above 0 and at most 1000");
  if (!track_output.empty() && !track_to_stdout() && !track_output.filename().string().ends_with(".track.csv"))
    throw UsageError("the face track is written as CSV: name it *.track.csv (or - for standard output)", track_output);
  if (!audio_output.empty() && to_lower(audio_output.extension().string()) != ".wav")
    throw UsageError("the speech is written as WAV: name it *.wav", audio_output);
  if (!alignment_output.empty()) {
    const auto format = alignment_format_for(alignment_output);
    if (!format || !can_write(*format))
      throw UsageError("unknown alignment format (expected .json, .lab or .TextGrid)", alignment_output);
  }
  const std::vector<fs::path> outputs{video_output, track_to_stdout() ? fs::path() : track_output, alignment_output,
                                      audio_output};
  for (std::size_t i = 0; i < outputs.size(); ++i)
    for (std::size_t j = i + 1; j < outputs.size(); ++j)
      if (!outputs[i].empty() && !outputs[j].empty()) ensure_not_an_input(outputs[j], {outputs[i]});
  speech.validate();
  video.validate();
}

AnimateReport animate(const AnimateOptions& options) {
  options.validate();
  const fs::path model_path = model_or_default(options.model, default_dynamics_model_path(), "--model");
  const fs::path aam_path =
      options.video_output.empty() ? fs::path() : model_or_default(options.aam, default_face_model_path(), "--aam");
  std::vector<fs::path> inputs{model_path};
  if (!aam_path.empty()) inputs.push_back(aam_path);
  if (!options.text_file.empty()) inputs.push_back(options.text_file);
  for (const fs::path& output : {options.video_output, options.track_output, options.alignment_output, options.audio_output})
    if (!output.empty() && output != "-") ensure_not_an_input(output, inputs);

  // Everything read, and every output opened, before the work: bad inputs fail at once.
  const std::string text = text_to_speak(options.text, options.text_file);
  const auto model = dynamics::load_model(model_path);
  std::optional<face::AamModel> aam;
  if (!aam_path.empty()) {
    aam.emplace(face::AamModel::load(aam_path));
    if (aam->parameter_count() != model->dim())
      throw Error(fmt::format("the face model has {} parameters, the dynamics model {} generates {}",
                              aam->parameter_count(), model_path.string(), model->dim()), aam_path);
  }
  if (!(model->fps() == options.fps))
    warn("{}: trained at {} fps, generating at {} fps", model_path.string(), model->fps().to_string(), options.fps.to_string());
  std::optional<AtomicOutput> track_file, audio_file;
  std::optional<TrackWriter> track_writer;
  const TrackMetadata metadata{{"model", model_path.string()}};
  if (options.track_to_stdout()) {
    track_writer.emplace(std::cout, options.fps, model->dim(), metadata);
    std::cout.flush();
  } else if (!options.track_output.empty()) {
    track_file.emplace(options.track_output);
    track_writer.emplace(track_file->stream(), options.fps, model->dim(), metadata);
  }
  if (!options.audio_output.empty()) audio_file.emplace(options.audio_output, /*binary=*/true);
  // The video's sound track must be whole before its first frame: the writer opens now, and
  // gets the speech and the frames once the speech is complete.
  std::optional<VideoWriter> video;
  if (aam) {
    // The writer creates its file with the first frame: a folder that cannot hold it is found now.
    const fs::path folder = fs::absolute(options.video_output).parent_path();
    if (!fs::is_directory(folder))
      throw Error("cannot create the video file: " + folder.string() + " is not a folder", options.video_output);
    video.emplace(options.video_output, aam->mean_frame.width, aam->mean_frame.height, options.fps, options.video);
  }

  AnimateReport report;
  const auto start = Clock::now();
  FaceFrameSink sink(*model, options.fps, track_writer ? &*track_writer : nullptr,
                     options.track_to_stdout() ? &std::cout : nullptr, start);
  Alignment alignment = speak(text, options.speech, sink);
  sink.finish();
  report.all_frames_seconds = seconds_since(start);
  report.first_frame_seconds = sink.first_frame_seconds().value_or(report.all_frames_seconds);
  report.speech_seconds = alignment.duration;
  const Track track = sink.take_track(model->dim());
  report.frames = track.frames();

  if (video) {
    const auto video_start = Clock::now();
    write_video(*video, *aam, track, sink.samples(), sink.sample_rate());
    report.video_seconds = seconds_since(video_start);
  }
  if (audio_file) {
    write_wav(audio_file->stream(), sink.samples(), sink.sample_rate());
    audio_file->commit();
  }
  if (track_file) track_file->commit();
  if (options.track_to_stdout() && !std::cout) throw Error("standard output: write failed");
  if (!options.alignment_output.empty()) {
    alignment.audio = options.audio_output.empty() ? options.video_output.filename().string() : options.audio_output.filename().string();
    write_alignment(options.alignment_output, alignment);
  }
  return report;
}

}  // namespace lipmotion::synth
