#include "face/tracker.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "media/video_decoder.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/label_io.hpp"
#include "track/track_io.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

void TrackOptions::validate() const {
  fit.validate();
  if (!(lost_residual > 0)) throw UsageError(fmt::format("--lost-residual must be positive, not {}", lost_residual));
}

FaceTracker::FaceTracker(const AamModel& model, const TrackOptions& options)
    : model_(model),
      options_((options.validate(), options)),
      landmarker_(options.predictor, options.detect_size),
      fitter_(model, options.fit) {}

FaceTrack track_video(const fs::path& video, const AamModel& model, const TrackOptions& options,
                      const phonetics::Alignment* alignment) {
  FaceTracker tracker(model, options);
  FaceTrack result = tracker.track(video, alignment);
  if (!result.face_found()) throw Error("no face found in any frame", video);
  return result;
}

AamFit FaceTracker::fit_in_window(const ImageView& image, const Points& around, const Eigen::VectorXd& shape_params,
                                  const Similarity& pose) {
  window_.frame(image, around, pose.scale() / model_.reference_pose.scale());
  AamFit fit = fitter_.fit(window_.view(), shape_params, pose.then(window_.to_window()));
  fit.pose = fit.pose.then(window_.to_image());
  return fit;
}

FaceTrack FaceTracker::track(const fs::path& video, const phonetics::Alignment* alignment) {
  const AamModel& model = model_;
  const TrackOptions& options = options_;
  media::VideoDecoder decoder(video);
  FaceTrack result;
  result.track.fps = decoder.frame_rate();
  result.landmarks.fps = decoder.frame_rate();
  std::vector<Eigen::VectorXd> features;
  std::optional<AamFit> previous;
  Points previous_points;  // the previous fit's mesh in the image
  media::VideoFrame frame;

  const auto restart = [&](const ImageView& image) -> std::optional<AamFit> {
    ++result.detections;
    const auto points = landmarker_.detect_and_predict(image);
    if (!points) return std::nullopt;
    const Points start = select_scheme_points(*points, model.scheme);
    const auto [pose, params] = model.explain_points(start);
    AamFit fit = fit_in_window(image, start, params, pose);
    if (fit.residual > options.lost_residual) return std::nullopt;
    return fit;
  };

  Progress progress("tracking " + video.filename().string(),
                    std::size_t(std::max<std::int64_t>(1, decoder.frame_count_estimate())));
  while (decoder.next_frame(frame)) {
    progress.advance();
    const ImageView image = view_of(frame);
    std::optional<AamFit> fit;
    if (previous) {
      fit = fit_in_window(image, previous_points, previous->shape_params, previous->pose);
      if (fit->residual > options.lost_residual) fit = restart(image);
    } else {
      fit = restart(image);
    }
    FramePose pose;
    if (fit) {
      previous = fit;
      previous_points = model.image_points(fit->shape_params, fit->pose);
      pose = {true, fit->pose, fit->gain, fit->bias, fit->residual};
      features.push_back(fit->combined);
      result.landmarks.frames.emplace_back(previous_points);
    } else {
      ++result.lost_frames;
      // Lost: hold the last good face (its pose too, so a render stays put); frames before the
      // first face are filled from it below.
      if (previous) pose = {false, previous->pose, previous->gain, previous->bias, previous->residual};
      features.push_back(previous ? previous->combined : Eigen::VectorXd());
      result.landmarks.frames.emplace_back();
    }
    result.poses.push_back(pose);
  }

  // Frames before the first face take the first face's parameters and pose; without any face,
  // every frame holds the model's mean face where the model's mean frame has it.
  std::size_t first = 0;
  while (first < result.poses.size() && !result.poses[first].found) ++first;
  const FramePose held = first < result.poses.size()
                             ? FramePose{false, result.poses[first].pose, result.poses[first].gain,
                                         result.poses[first].bias, result.poses[first].residual}
                             : FramePose{false, model.mean_frame_pose, model.mean_gain, model.mean_bias, 0};
  const Eigen::VectorXd held_features =
      first < features.size() ? features[first] : Eigen::VectorXd::Zero(model.parameter_count());
  for (std::size_t f = 0; f < first; ++f) {
    features[f] = held_features;
    result.poses[f] = held;
  }
  const std::size_t frames = features.size();
  result.track.features.resize(Eigen::Index(frames), model.parameter_count());
  for (std::size_t f = 0; f < frames; ++f) result.track.features.row(Eigen::Index(f)) = features[f].transpose();
  result.track.phones = alignment ? phonetics::label_frames(alignment->phones, result.track.fps, frames)
                                  : std::vector<phonetics::PhoneId>(frames, phonetics::kNoPhone);
  return result;
}

fs::path pose_path_for(const fs::path& track_path) {
  const std::string name = track_path.filename().string();
  const std::string suffix = ".track.csv";
  if (name.size() > suffix.size() && name.ends_with(suffix))
    return track_path.parent_path() / (name.substr(0, name.size() - suffix.size()) + ".pose.csv");
  return track_path.parent_path() / (name + ".pose.csv");
}

void write_poses(const fs::path& path, FrameRate fps, const std::vector<FramePose>& poses) {
  write_atomically(path, [&](std::ostream& out) {
    out << "# fps=" << fps.to_string() << "\nframe,t,found,scale,rotation,tx,ty,gain,bias,residual\n";
    for (std::size_t f = 0; f < poses.size(); ++f) {
      const FramePose& p = poses[f];
      out << fmt::format("{},{:.6f},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g}\n", f,
                         fps.frame_time(std::int64_t(f)), p.found ? 1 : 0, p.pose.scale(), p.pose.rotation(), p.pose.tx,
                         p.pose.ty, p.gain, p.bias, p.residual);
    }
  });
}

std::vector<FramePose> read_poses(const fs::path& path) {
  const std::string text = read_file(path);
  std::vector<FramePose> poses;
  bool header = false;
  std::size_t line_number = 0;
  for (auto line : split(text, '\n')) {
    ++line_number;
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split(line, ',');
    if (!header) {
      if (line != "frame,t,found,scale,rotation,tx,ty,gain,bias,residual")
        throw Error("not a pose file (header must be frame,t,found,scale,rotation,tx,ty,gain,bias,residual)", path);
      header = true;
      continue;
    }
    double v[10];
    for (std::size_t i = 0; i < 10; ++i) {
      const auto value = fields.size() == 10 ? parse_number(fields[i]) : std::nullopt;
      if (!value) throw Error(fmt::format("line {}: expected 10 numbers", line_number), path);
      v[i] = *value;
    }
    if (std::size_t(v[0]) != poses.size())
      throw Error(fmt::format("line {}: frames must count 0, 1, 2 …", line_number), path);
    if (!(v[3] > 0) || !(v[7] > 0))
      throw Error(fmt::format("line {}: scale and gain must be positive", line_number), path);
    poses.push_back({v[2] != 0, Similarity::from_pose(v[3], v[4], v[5], v[6]), v[7], v[8], v[9]});
  }
  if (poses.empty()) throw Error("no frames in this pose file", path);
  return poses;
}

FaceTrack track_to_files(const TrackFilesRequest& request) {
  std::vector<fs::path> inputs = {request.video, request.model};
  if (!request.alignment.empty()) inputs.push_back(request.alignment);
  const fs::path pose_output = pose_path_for(request.output);
  for (const auto& out : {request.output, request.landmarks_output, pose_output})
    if (!out.empty()) ensure_not_an_input(out, inputs);
  request.options.validate();
  const AamModel model = AamModel::load(request.model);
  std::optional<phonetics::Alignment> alignment;
  if (!request.alignment.empty()) alignment = phonetics::read_alignment(request.alignment);
  FaceTrack result = track_video(request.video, model, request.options, alignment ? &*alignment : nullptr);
  write_track_files(result, request, model);
  return result;
}

void write_track_files(FaceTrack& result, const TrackFilesRequest& request, const AamModel& model) {
  const fs::path pose_output = pose_path_for(request.output);
  result.track.metadata = {{"source", request.video.filename().string()},
                           {"face_model", request.model.filename().string()},
                           {"face_model_id", model.id()},
                           {"pose", pose_output.filename().string()},
                           {"lost_frames", std::to_string(result.lost_frames)}};
  write_poses(pose_output, result.track.fps, result.poses);
  if (!request.landmarks_output.empty()) write_landmarks_csv(request.landmarks_output, result.landmarks);
  track::write_track(request.output, result.track);
}

}  // namespace lipmotion::face
