#include "face/render.hpp"

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "phonetics/track_io.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

FaceRenderer::FaceRenderer(const AamModel& model) : model_(model), texture_(model.texture_size()) {}

void FaceRenderer::draw(const Eigen::VectorXd& combined, const Similarity& pose, double gain, double bias, RgbImage& target) {
  if (combined.size() != model_.parameter_count())
    throw Error(fmt::format("the track has {} parameters per frame, the face model {}", combined.size(), model_.parameter_count()));
  model_.texture_of(combined, texture_.data());
  texture_.array() = texture_.array() * float(gain) + float(bias);
  points_ = model_.image_points(model_.shape_params_of(combined), pose);
  model_.warp().draw(texture_.data(), points_, target, buffer_);
}

RenderReport render_to_file(const RenderRequest& request) {
  std::vector<fs::path> inputs = {request.track, request.model};
  for (const auto& p : {request.background, request.audio, request.pose})
    if (!p.empty()) inputs.push_back(p);
  ensure_not_an_input(request.output, inputs);
  request.video.validate();
  const AamModel model = AamModel::load(request.model);
  const Track track = read_track(request.track);
  if (track.frames() == 0) throw Error("the track has no frames", request.track);
  check_made_for(track, model, request.model, request.track);
  if (track.dim() != model.parameter_count())
    throw Error(fmt::format("has {} parameters per frame but the face model {} has {}", track.dim(),
                            request.model.filename().string(), model.parameter_count()), request.track);

  RenderReport report;
  std::vector<FramePose> poses;
  if (!request.pose.empty()) {
    poses = read_poses(request.pose);
    report.pose_source = request.pose.string();
  } else if (!request.background.empty()) {
    poses = track_video(request.background, model, request.background_fit).poses;
    report.pose_source = "the face model fitted to " + request.background.string();
  } else {
    poses = {FramePose{true, model.mean_frame_pose, model.mean_gain, model.mean_bias, 0}};
    report.pose_source = "the model's mean frame";
  }

  std::optional<VideoDecoder> background;
  RgbImage canvas;
  VideoFrame frame;
  bool background_left = false;
  if (!request.background.empty()) {
    background.emplace(request.background);
    background_left = background->next_frame(frame);
  }
  const int width = background ? background->width() : model.mean_frame.width;
  const int height = background ? background->height() : model.mean_frame.height;
  VideoWriter writer(request.output, width, height, track.fps, request.video);
  if (!request.audio.empty()) {
    AudioClip clip = decode_audio(request.audio, 48000);
    writer.set_audio(std::move(clip.samples), clip.sample_rate);
  }
  FaceRenderer renderer(model);
  canvas = background ? RgbImage(width, height) : model.mean_frame;
  for (std::size_t f = 0; f < track.frames(); ++f) {
    if (background) {
      // A background shorter than the track holds its last frame (next_frame leaves it in place).
      if (f > 0 && background_left) background_left = background->next_frame(frame);
      canvas.pixels.assign(frame.rgb.begin(), frame.rgb.end());
    } else {
      canvas.pixels = model.mean_frame.pixels;
    }
    const FramePose& pose = poses[std::min(f, poses.size() - 1)];
    renderer.draw(track.features.row(Eigen::Index(f)).transpose(), pose.pose, pose.gain, pose.bias, canvas);
    writer.write_frame(canvas.pixels.data(), std::ptrdiff_t(canvas.width) * 3);
  }
  writer.finish();
  report.frames = track.frames();
  return report;
}

}  // namespace lipmotion::face
