#include "export/exports.hpp"

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/speaker_locator.hpp"
#include "export/face_geometry.hpp"
#include "phonetics/label_io.hpp"
#include "track/track_io.hpp"

namespace lipmotion::exports {
namespace fs = std::filesystem;

std::vector<fs::path> ExportRequest::outputs() const {
  std::vector<fs::path> given;
  for (const fs::path& file : {cues, visemes, blendshapes, landmarks})
    if (!file.empty()) given.push_back(file);
  return given;
}

void ExportRequest::validate() const {
  ShapeSet::parse(extended_shapes);
  if (!cues.empty()) exporter_for(ExportKind::cues, cues);
  if (!visemes.empty()) exporter_for(ExportKind::visemes, visemes);
  if (!blendshapes.empty()) exporter_for(ExportKind::blendshapes, blendshapes);
  if (!landmarks.empty() && !landmarks.filename().string().ends_with(".csv"))
    throw UsageError("--landmarks-out writes CSV: name it *.landmarks.csv", landmarks);
  const std::vector<fs::path> given = outputs();
  for (std::size_t i = 0; i < given.size(); ++i)
    for (std::size_t j = i + 1; j < given.size(); ++j) ensure_not_an_input(given[j], {given[i]});
}

ExportSession::ExportSession(const ExportRequest& request, const fs::path& face_model, const fs::path& speaker,
                             const std::vector<fs::path>& inputs, MissingCalibration missing)
    : request_(request) {
  if (!active()) return;
  request_.validate();
  face_model_file_ = resolve_model(face_model, speaker, SpeakerModel::face);
  const fs::path& face_model_file = face_model_file_;
  shape_set_ = ShapeSet::parse(request_.extended_shapes);
  std::vector<fs::path> all_inputs{face_model_file};
  for (const fs::path& input : inputs)
    if (!input.empty()) all_inputs.push_back(input);
  for (const fs::path& output : request_.outputs()) {
    ensure_not_an_input(output, all_inputs);
    const fs::path folder = fs::absolute(output).parent_path();
    if (!fs::is_directory(folder))
      throw Error("cannot create the file: " + folder.string() + " is not a folder", output);
  }
  model_ = face::AamModel::load(face_model_file);
  if (missing == MissingCalibration::fail || fs::exists(calibration_file_for(face_model_file)))
    calibration_ = load_calibration_for(model_, face_model_file);
}

void ExportSession::write_generated(const track::Track& track, double duration_seconds, const fs::path& sound_file) {
  if (!active()) return;
  write(track, {model_.mean_frame_pose}, duration_seconds, sound_file);
}

void ExportSession::write_generated_file(const fs::path& track_file, const fs::path& labels) {
  if (!active()) return;
  const track::Track track = track::read_track(track_file);
  double end = track.fps.frame_time(static_cast<std::int64_t>(track.frames()));
  if (!labels.empty()) {
    const phonetics::Alignment alignment = phonetics::read_alignment(labels);
    if (!alignment.phones.empty()) end = alignment.phones.back().end;
  }
  write_generated(track, end, {});
}

void ExportSession::write_tracked(const track::Track& track, const std::vector<face::FramePose>& poses,
                                  const fs::path& video) {
  if (!active()) return;
  if (!calibration_) calibration_ = calibrate_mouth(FaceGeometry(model_), {track});
  std::vector<face::Similarity> placed;
  for (const face::FramePose& pose : poses) placed.push_back(pose.pose);
  write(track, placed, track.fps.frame_time(static_cast<std::int64_t>(track.frames())), video);
}

void ExportSession::write(const track::Track& track, const std::vector<face::Similarity>& poses,
                          double duration_seconds, const fs::path& sound_file) {
  face::check_made_for(track, model_, face_model_file_, "the exported track");
  if (track.dim() != model_.parameter_count())
    throw Error(fmt::format("the track has {} parameters, the face model {}", track.dim(), model_.parameter_count()),
                face_model_file_);
  if (poses.size() != 1 && poses.size() != track.frames())
    throw Error(fmt::format("{} poses for {} frames", poses.size(), track.frames()));
  const FaceGeometry geometry(model_);
  std::vector<MouthFrame> frames(track.frames());
  face::LandmarkTrack landmarks{track.fps, {}};
  for (std::size_t f = 0; f < track.frames(); ++f) {
    const Eigen::VectorXd combined = track.features.row(static_cast<Eigen::Index>(f)).transpose();
    frames[f] = {track.phones[f], geometry.measures(combined)};
    if (!request_.landmarks.empty())
      landmarks.frames.emplace_back(geometry.image_points(combined, poses[poses.size() == 1 ? 0 : f]));
  }
  const std::string sound = sound_file.empty() ? std::string() : fs::absolute(sound_file).string();
  const Animation animation = make_animation(frames, track.fps, duration_seconds, sound, *calibration_, shape_set_);

  // Every file complete before any replaces what was there.
  std::vector<std::unique_ptr<AtomicOutput>> files;
  const std::pair<ExportKind, const fs::path*> exports[] = {{ExportKind::cues, &request_.cues},
                                                            {ExportKind::visemes, &request_.visemes},
                                                            {ExportKind::blendshapes, &request_.blendshapes}};
  for (const auto& [kind, file] : exports) {
    if (file->empty()) continue;
    files.push_back(std::make_unique<AtomicOutput>(*file));
    exporter_for(kind, *file)->write(animation, files.back()->stream());
  }
  for (const auto& file : files) file->commit();
  if (!request_.landmarks.empty()) face::write_landmarks_csv(request_.landmarks, landmarks);
}

void FrameRecorder::add(phonetics::PhoneId phone, const Eigen::VectorXd& features) {
  if (!track_.phones.empty() && std::size_t(features.size()) != values_.size() / track_.phones.size())
    throw Error("a stream's frames differ in size");
  track_.phones.push_back(phone);
  values_.insert(values_.end(), features.data(), features.data() + features.size());
}

track::Track FrameRecorder::take() {
  const auto rows = static_cast<Eigen::Index>(track_.phones.size());
  const Eigen::Index dim = rows == 0 ? 0 : static_cast<Eigen::Index>(values_.size()) / rows;
  track_.features = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values_.data(), rows, dim);
  values_.clear();
  return std::move(track_);
}

}  // namespace lipmotion::exports
