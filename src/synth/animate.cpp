#include "synth/animate.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "align/tasks.hpp"
#include "audio/video_frame_features.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/speaker_locator.hpp"
#include "core/text.hpp"
#include "dynamics/live_frames.hpp"
#include "dynamics/model.hpp"
#include "dynamics/tasks.hpp"
#include "face/aam_model.hpp"
#include "face/blink_model.hpp"
#include "face/head_motion.hpp"
#include "face/render.hpp"
#include "media/audio_decoder.hpp"
#include "phonetics/label_io.hpp"
#include "synth/espeak_phones.hpp"
#include "synth/face_phones.hpp"
#include "synth/say.hpp"
#include "synth/wav_file.hpp"
#include "track/track_io.hpp"

namespace lipmotion::synth {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Speech in, face frames out as soon as the model can give them: eSpeak's final phone
// intervals go into the live frame stream (dynamics::LiveFrames, as for `stream` and the C
// library), and whatever frames it releases are kept (and written to the track file).
class FaceFrameSink final : public SpeechSink {
 public:
  // `flush`: the stream to flush after every row (standard output, for a live consumer).
  FaceFrameSink(const dynamics::DynamicsModel& model, dynamics::Generation generation, FrameRate fps,
                track::TrackWriter* writer, std::ostream* flush, Clock::time_point start)
      : frames_(model, fps, generation), writer_(writer), flush_(flush), frame_(model.dim()), start_(start) {
    track_.fps = fps;
  }

  void start(int sample_rate) override { sample_rate_ = sample_rate; }
  void audio(std::span<const std::int16_t> samples) override {
    samples_.insert(samples_.end(), samples.begin(), samples.end());
  }
  void phones(std::span<const phonetics::PhoneInterval> intervals) override {
    for (const phonetics::PhoneInterval& interval : intervals) {
      frames_.add(interval);
      pop_ready();
    }
  }

  // No more speech: the last frames.
  void finish() {
    frames_.finish();
    pop_ready();
  }

  int sample_rate() const { return sample_rate_; }
  const std::vector<std::int16_t>& samples() const { return samples_; }
  track::Track take_track(Eigen::Index dim) {
    track_.features.resize(static_cast<Eigen::Index>(track_.phones.size()), dim);
    for (std::size_t f = 0; f < track_.phones.size(); ++f)
      track_.features.row(static_cast<Eigen::Index>(f)) =
          Eigen::Map<const Eigen::RowVectorXd>(rows_.data() + f * static_cast<std::size_t>(dim), dim);
    return std::move(track_);
  }
  std::optional<double> first_frame_seconds() const { return first_frame_; }

 private:
  void pop_ready() {
    phonetics::PhoneId phone = phonetics::kNoPhone;
    while (frames_.pop(phone, frame_.data())) {
      if (!first_frame_) first_frame_ = seconds_since(start_);
      if (writer_ != nullptr) writer_->write(track_.phones.size(), phone, frame_.data());
      if (flush_ != nullptr) flush_->flush();
      track_.phones.push_back(phone);
      rows_.insert(rows_.end(), frame_.data(), frame_.data() + frame_.size());
    }
  }

  dynamics::LiveFrames frames_;
  track::TrackWriter* writer_;
  std::ostream* flush_;
  Eigen::VectorXd frame_;
  Clock::time_point start_;
  std::vector<double> rows_;
  track::Track track_;
  int sample_rate_ = 0;
  std::vector<std::int16_t> samples_;
  std::optional<double> first_frame_;
};

// The seeds of the head's motion and of the blinks: every video of the same length moves and
// blinks the same way.
constexpr std::uint64_t kHeadMotionSeed = 2007;
constexpr std::uint64_t kBlinkSeed = 1996;

// The speaker's head motion and blinks, for a video drawn over the face model's mean frame.
struct SpeakerMotion {
  std::optional<face::HeadMotionModel> head;
  std::optional<face::BlinkModel> blinks;
};

// Each frame's face over the model's mean frame, at its mean lighting and at its mean pose moved
// by the head's motion (the whole frame moves with it), its eyes closing as the speaker's blinks
// did, with the speech.
void write_video(media::VideoWriter& writer, const face::AamModel& aam, const SpeakerMotion& motion,
                 const track::Track& track, std::vector<float> samples, int sample_rate) {
  writer.set_audio(std::move(samples), sample_rate);
  face::FaceRenderer renderer(aam);
  face::RgbImage canvas = aam.mean_frame;
  Eigen::VectorXd parameters(track.dim());
  const std::vector<face::HeadOffset> offsets = motion.head
                                                    ? motion.head->sample(track.frames(), track.fps, kHeadMotionSeed)
                                                    : std::vector<face::HeadOffset>(track.frames());
  std::vector<double> closures(track.frames(), 0.0);
  if (motion.blinks) motion.blinks->sample_closure(track.fps, kBlinkSeed, closures);
  for (Eigen::Index f = 0; f < static_cast<Eigen::Index>(track.frames()); ++f) {
    const face::Similarity pose = offsets[std::size_t(f)].applied_to(aam.mean_frame_pose);
    const face::Similarity mean_to_frame = aam.mean_frame_pose.inverse().then(pose);
    if (motion.head) {
      face::move_image(aam.mean_frame.view(), mean_to_frame, canvas);
    } else {
      canvas.pixels = aam.mean_frame.pixels;
    }
    parameters = track.features.row(f).transpose();
    renderer.draw(parameters, pose, aam.mean_gain, aam.mean_bias, canvas);
    if (motion.blinks) face::draw_blink(*motion.blinks, closures[std::size_t(f)], mean_to_frame, canvas);
    writer.write_frame(canvas.pixels.data(), std::ptrdiff_t(canvas.width) * 3);
  }
  writer.finish();
}

// The speaker's head motion and blinks beside its face model, unless turned off; a face model
// without them (made before they were learnt) animates with a still head and open eyes.
SpeakerMotion motion_for(const fs::path& aam_path, const face::AamModel& aam, bool still_head, bool no_blinks) {
  SpeakerMotion motion;
  const fs::path head = face::head_motion_path_for(aam_path), blinks = face::blinks_path_for(aam_path);
  if (!still_head) {
    if (fs::exists(head))
      motion.head = face::HeadMotionModel::load(head);
    else
      info("{}: no head motion beside the face model, the head stays still", head.string());
  }
  if (!no_blinks) {
    if (fs::exists(blinks))
      motion.blinks = face::BlinkModel::load(blinks);
    else
      info("{}: no blinks beside the face model, the eyes stay open", blinks.string());
  }
  if (motion.blinks &&
      (motion.blinks->frame_width != aam.mean_frame.width || motion.blinks->frame_height != aam.mean_frame.height))
    throw Error(fmt::format("the blinks were learnt for a {}x{} mean frame, the face model's is {}x{}",
                            motion.blinks->frame_width, motion.blinks->frame_height, aam.mean_frame.width,
                            aam.mean_frame.height),
                blinks);
  return motion;
}

// The phones of recorded speech: the given alignment, or forced alignment to its words, or
// phone recognition. The aligner's refusals (no speech where the words should be, a transcript
// that does not fit) come out as its Error, naming the audio.
phonetics::Alignment align_audio(const AnimateOptions& options) {
  if (!options.alignment.empty()) return phonetics::read_alignment(options.alignment);
  if (!options.text.empty() || !options.transcript.empty()) {
    align::AlignRequest request;
    request.media = options.audio;
    request.transcript = {options.text, options.transcript, options.pronunciation};
    request.model = resolve_model(options.aligner, options.speaker, SpeakerModel::aligner);
    request.options = options.align;
    return align::align_speech(request).alignment;
  }
  align::RecognizeRequest request;
  request.media = options.audio;
  request.model = resolve_model(options.aligner, options.speaker, SpeakerModel::aligner);
  request.max_score_deviations = options.align.max_score_deviations;
  phonetics::Alignment alignment = align::recognize_speech(request);
  if (std::none_of(alignment.phones.begin(), alignment.phones.end(), [](const phonetics::PhoneInterval& p) {
        return p.phone != phonetics::kSilence && p.phone != phonetics::kBreath;
      }))
    throw Error("no speech recognised in the audio (nothing to animate)", options.audio);
  return alignment;
}

// The input's sound for the video at its own sample rate, mono, when the AAC encoder takes
// that rate (all the usual ones); otherwise at 48 kHz. Decoding is what tells the rate, so a
// file not at 48 kHz is decoded twice (a few milliseconds for a GRID clip).
media::AudioClip decode_sound(const fs::path& media) {
  constexpr std::array kAacRates{96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000};
  media::AudioClip clip = media::decode_audio(media, 48000);
  if (clip.source_sample_rate != clip.sample_rate &&
      std::find(kAacRates.begin(), kAacRates.end(), clip.source_sample_rate) != kAacRates.end())
    clip = media::decode_audio(media, clip.source_sample_rate);
  return clip;
}

// A given alignment must be this audio's: it may end up to this far from the audio's end (other
// tools' alignments may run to a video's end, GRID's 22 ms past the sound, or stop a little short).
constexpr double kAlignmentEndTolerance = 0.1;  // seconds

void check_alignment_fits(const phonetics::Alignment& alignment, double audio_duration, const fs::path& file) {
  if (alignment.phones.empty()) throw Error("the alignment has no phones", file);
  const double end = alignment.phones.back().end;
  if (std::abs(end - audio_duration) > kAlignmentEndTolerance)
    throw Error(fmt::format("the alignment ends at {:.3f} s but the audio lasts {:.3f} s: not this audio's alignment",
                            end, audio_duration),
                file);
}

}  // namespace

void AnimateOptions::validate() const {
  if (from_audio()) {
    if (!text_file.empty())
      throw UsageError(
          "--text-file is text for eSpeak NG to speak: with --audio give its words with --text or --transcript");
    if (!text.empty() && !transcript.empty())
      throw UsageError("give the audio's words with --text or --transcript, not both");
    if (!text.empty() && trim(text).empty())
      throw UsageError("--text is blank: give the audio's words, or none for phone recognition");
    if (!alignment.empty() && (!text.empty() || !transcript.empty()))
      throw UsageError("--alignment already times the audio's phones: give no --text or --transcript with it");
    if (!alignment.empty() && !aligner.empty())
      throw UsageError("--alignment and --aligner: the alignment needs no aligner");
    const auto given_format = alignment.empty() ? std::nullopt : phonetics::alignment_format_for(alignment);
    if (!alignment.empty() && (!given_format || *given_format == phonetics::AlignmentFormat::grid_align))
      throw UsageError(given_format
                           ? "a GRID .align times the words, not their phones: give it as --transcript to align them"
                           : "unknown alignment format (expected .json, .lab or .TextGrid)",
                       alignment);
    if (!audio_output.empty())
      throw UsageError("--audio-out writes eSpeak NG's speech: with --audio the sound is the input itself",
                       audio_output);
  } else {
    if (!transcript.empty() || !alignment.empty() || !aligner.empty() || !pronunciation.lexicons.empty() ||
        !pronunciation.guess || align != align::AlignOptions{})
      throw UsageError(
          "--transcript, --alignment, --aligner, the lexicon options (--lexicon, --strict-lexicon) and "
          "the aligner's (--mismatch-threshold, --no-boundary-corrections …) go with --audio");
    if (!text.empty() && !text_file.empty()) throw UsageError("give --text or --text-file, not both");
    if (trim(text).empty() && text_file.empty())
      throw UsageError("no text to speak and no --audio (give --text \"…\", --text-file FILE or --audio MEDIA)");
  }
  if (video_output.empty() && track_output.empty() && alignment_output.empty() && audio_output.empty() &&
      !exports.any())
    throw UsageError("no output given (-o OUT.mp4, --track-out, --alignment-out, --audio-out or an export)");
  if (fps.num <= 0 || fps.den <= 0 || fps.value() > 1000.0) throw UsageError("--fps must be above 0 and at most 1000");
  if (!track_output.empty() && !track_to_stdout() && !track_output.filename().string().ends_with(".track.csv"))
    throw UsageError("the face track is written as CSV: name it *.track.csv (or - for standard output)", track_output);
  if (!audio_output.empty() && to_lower(audio_output.extension().string()) != ".wav")
    throw UsageError("the speech is written as WAV: name it *.wav", audio_output);
  if (!alignment_output.empty()) {
    const auto format = phonetics::alignment_format_for(alignment_output);
    if (!format || !phonetics::can_write(*format))
      throw UsageError("unknown alignment format (expected .json, .lab or .TextGrid)", alignment_output);
  }
  std::vector<fs::path> outputs{video_output, track_to_stdout() ? fs::path() : track_output, alignment_output,
                                audio_output};
  exports.validate();
  for (const fs::path& file : exports.outputs()) outputs.push_back(file);
  for (std::size_t i = 0; i < outputs.size(); ++i)
    for (std::size_t j = i + 1; j < outputs.size(); ++j)
      if (!outputs[i].empty() && !outputs[j].empty()) ensure_not_an_input(outputs[j], {outputs[i]});
  speech.validate();
  video.validate();
}

namespace {

// Text spoken by eSpeak: its phonemes go to the speaker's phones by his own mouth shapes
// (face_phones.hpp), which the face model shows.
bool speaks_text(const AnimateOptions& options) { return !options.from_audio(); }

// The files `animate` reads, each resolved to the speaker's when not given.
struct AnimateInputs {
  fs::path model;  // the dynamics model
  fs::path aam;    // the face model; empty without a video or text to speak
  std::vector<fs::path> all;
};

// The inputs, checked not to be any of the outputs.
AnimateInputs resolve_inputs(const AnimateOptions& options) {
  AnimateInputs inputs;
  inputs.model = resolve_model(options.model, options.speaker, SpeakerModel::dynamics);
  if (!options.video_output.empty() || speaks_text(options))
    inputs.aam = resolve_model(options.aam, options.speaker, SpeakerModel::face);
  inputs.all.push_back(inputs.model);
  if (!inputs.aam.empty()) inputs.all.push_back(inputs.aam);
  for (const fs::path& input : {options.text_file, options.audio, options.transcript, options.alignment})
    if (!input.empty()) inputs.all.push_back(input);
  if (options.from_audio() && options.alignment.empty())
    inputs.all.push_back(resolve_model(options.aligner, options.speaker, SpeakerModel::aligner));
  for (const fs::path& output :
       {options.video_output, options.track_output, options.alignment_output, options.audio_output})
    if (!output.empty() && output != "-") ensure_not_an_input(output, inputs.all);
  return inputs;
}

// The face model (for the video, or for the mouth shapes of text spoken), for text its mouth
// calibration (the speaker's own mouth shapes: face_phones.hpp) and, for the video, its head
// motion; checked to be the dynamics model's face.
struct SpeakerFace {
  std::optional<face::AamModel> aam;
  std::optional<exports::MouthCalibration> calibration;
  SpeakerMotion motion;
};

SpeakerFace load_face(const AnimateOptions& options, const AnimateInputs& inputs,
                      const dynamics::DynamicsModel& model) {
  SpeakerFace face;
  if (inputs.aam.empty()) return face;
  face.aam.emplace(face::AamModel::load(inputs.aam));
  if (!options.video_output.empty())
    face.motion = motion_for(inputs.aam, *face.aam, options.still_head, options.no_blinks);
  if (face.aam->parameter_count() != model.dim())
    throw Error(fmt::format("the face model has {} parameters, the dynamics model {} generates {}",
                            face.aam->parameter_count(), inputs.model.string(), model.dim()),
                inputs.aam);
  if (!model.face_model_id().empty() && model.face_model_id() != face.aam->id())
    throw Error(fmt::format("the dynamics model {} was trained on tracks of another face model ({}, this one is {}): "
                            "give the face model of the same speaker",
                            inputs.model.string(), model.face_model_id(), face.aam->id()),
                inputs.aam);
  if (speaks_text(options)) face.calibration = mouth_shapes_for(*face.aam, inputs.aam);
  return face;
}

// The outputs opened before the work, so that one that cannot be written fails at once.
struct AnimateOutputs {
  std::optional<AtomicOutput> track_file, audio_file;
  std::optional<track::TrackWriter> track_writer;
  std::optional<media::VideoWriter> video;
};

void open_outputs(const AnimateOptions& options, const AnimateInputs& inputs, const dynamics::DynamicsModel& model,
                  const std::optional<face::AamModel>& aam, AnimateOutputs& outputs) {
  track::TrackMetadata metadata{{"model", inputs.model.string()}};
  if (!model.face_model_id().empty()) metadata.emplace_back("face_model_id", model.face_model_id());
  if (options.from_audio()) metadata.emplace_back("source", options.audio.filename().string());
  if (options.track_to_stdout()) {
    outputs.track_writer.emplace(std::cout, options.fps, model.dim(), metadata);
    std::cout.flush();
  } else if (!options.track_output.empty()) {
    outputs.track_file.emplace(options.track_output);
    outputs.track_writer.emplace(outputs.track_file->stream(), options.fps, model.dim(), metadata);
  }
  if (!options.audio_output.empty()) outputs.audio_file.emplace(options.audio_output, /*binary=*/true);
  // The video writer and the alignment's writer create their files at the end: a folder that
  // cannot hold them is found now.
  for (const fs::path& output : {options.video_output, options.alignment_output}) {
    if (output.empty()) continue;
    const fs::path folder = fs::absolute(output).parent_path();
    if (!fs::is_directory(folder))
      throw Error("cannot create the file: " + folder.string() + " is not a folder", output);
  }
  // The video's sound track must be whole before its first frame: the writer opens now, and
  // gets the speech and the frames once the speech is complete.
  if (!options.video_output.empty())
    outputs.video.emplace(options.video_output, aam->mean_frame.width, aam->mean_frame.height, options.fps,
                          options.video);
}

// The speech's phones into `sink`, frame by frame: recorded speech aligned (or recognised), or
// `text` spoken by eSpeak NG. Returns the alignment; sets the report's speech and align times.
phonetics::Alignment speech_to_frames(const AnimateOptions& options, const std::string& text,
                                      const std::optional<media::AudioClip>& recorded,
                                      const dynamics::DynamicsModel& model, const SpeakerFace& face,
                                      FaceFrameSink& sink, Clock::time_point start, AnimateReport& report) {
  if (!recorded) {
    SpeechOptions speech = options.speech;
    speak_as_speaker(speech, model, face.calibration ? &*face.calibration : nullptr);
    phonetics::Alignment alignment =
        speak(text, speech, sink, options.text_file.empty() ? fs::path("the text") : options.text_file);
    report.speech_seconds = alignment.duration;
    return alignment;
  }
  phonetics::Alignment alignment = align_audio(options);
  report.align_seconds = seconds_since(start);
  if (!options.alignment.empty()) check_alignment_fits(alignment, recorded->duration(), options.alignment);
  // The whole alignment at once: the frames are the same as if it had streamed in.
  try {
    sink.phones(alignment.phones);
  } catch (const Error&) {
    std::throw_with_nested(
        Error("cannot animate its phones", options.alignment.empty() ? options.audio : options.alignment));
  }
  report.speech_seconds = recorded->duration();
  return alignment;
}

// Whether the frames get the model's audio conditioning: recorded speech (whose voice is the one
// the conditioning learnt, or at least a recording; eSpeak's is neither) and a generation that adds it.
bool conditions_on_audio(const AnimateOptions& options, const dynamics::DynamicsModel& model) {
  return options.from_audio() && !options.no_audio_conditioning && model.audio_conditioning() != nullptr &&
         dynamics::adds_audio_conditioning(options.generation);
}

// The conditioning's correction added to the whole track, which it needs: each frame's correction
// reads the audio a few frames ahead.
void condition_on_audio(track::Track& track, const dynamics::DynamicsModel& model, const AnimateOptions& options,
                        const fs::path& model_file) {
  dynamics::check_audio_recipe(model, std::string(audio::kVideoFrameFeaturesName), model_file);
  const FeatureMatrix features = audio::video_frame_features(options.audio, track.fps, track.frames());
  std::vector<phonetics::PhoneId> phones = track.phones;
  for (phonetics::PhoneId& phone : phones) phone = model.parents()[phone];
  model.audio_conditioning()->correct(track.features, features, phones);
}

}  // namespace

AnimateReport animate(const AnimateOptions& options) {
  options.validate();
  const AnimateInputs inputs = resolve_inputs(options);
  // Everything read, and every output opened, before the work: bad inputs fail at once.
  const std::string text = options.from_audio() ? std::string() : text_to_speak(options.text, options.text_file);
  const auto model = dynamics::load_model(inputs.model);
  SpeakerFace face = load_face(options, inputs, *model);
  exports::ExportSession exported(options.exports, options.aam, options.speaker, inputs.all);
  if (!(model->fps() == options.fps))
    warn("{}: trained at {} fps, generating at {} fps", inputs.model.string(), model->fps().to_string(),
         options.fps.to_string());
  // The sound of recorded speech, decoded first: a missing or unreadable file fails before the aligner.
  std::optional<media::AudioClip> recorded;
  if (options.from_audio()) {
    recorded.emplace(decode_sound(options.audio));
    check_duration(recorded->duration(), options.speech.max_duration, options.audio);
  }
  AnimateOutputs outputs;
  open_outputs(options, inputs, *model, face.aam, outputs);

  AnimateReport report;
  const auto start = Clock::now();
  // With the audio conditioning the rows are written once the whole track is corrected.
  const bool conditioned = conditions_on_audio(options, *model);
  track::TrackWriter* const writer_per_frame = outputs.track_writer && !conditioned ? &*outputs.track_writer : nullptr;
  FaceFrameSink sink(*model, options.generation, options.fps, writer_per_frame,
                     options.track_to_stdout() && !conditioned ? &std::cout : nullptr, start);
  phonetics::Alignment alignment = speech_to_frames(options, text, recorded, *model, face, sink, start, report);
  sink.finish();
  track::Track track = sink.take_track(model->dim());
  if (conditioned) {
    condition_on_audio(track, *model, options, inputs.model);
    if (outputs.track_writer)
      for (std::size_t f = 0; f < track.frames(); ++f)
        outputs.track_writer->write(f, track.phones[f], track.features.row(static_cast<Eigen::Index>(f)).data());
    if (options.track_to_stdout()) std::cout.flush();
  }
  report.all_frames_seconds = seconds_since(start);
  report.first_frame_seconds =
      conditioned ? report.all_frames_seconds : sink.first_frame_seconds().value_or(report.all_frames_seconds);
  report.frames = track.frames();

  // The outputs written.
  if (outputs.video) {
    const auto video_start = Clock::now();
    if (recorded) {
      write_video(*outputs.video, *face.aam, face.motion, track, std::move(recorded->samples), recorded->sample_rate);
    } else {
      write_video(*outputs.video, *face.aam, face.motion, track,
                  std::vector<float>(sink.samples().begin(), sink.samples().end()), sink.sample_rate());
    }
    report.video_seconds = seconds_since(video_start);
  }
  if (outputs.audio_file) {
    write_wav(outputs.audio_file->stream(), sink.samples(), sink.sample_rate());
    outputs.audio_file->commit();
  }
  if (outputs.track_file) outputs.track_file->commit();
  if (options.track_to_stdout() && !std::cout) throw Error("standard output: write failed");
  if (!options.alignment_output.empty()) {
    const fs::path& sound = options.from_audio()           ? options.audio
                            : options.audio_output.empty() ? options.video_output
                                                           : options.audio_output;
    alignment.audio = sound.filename().string();
    phonetics::write_alignment(options.alignment_output, alignment);
  }
  exported.write_generated(track, report.speech_seconds, options.from_audio() ? options.audio : options.audio_output);
  return report;
}

}  // namespace lipmotion::synth
