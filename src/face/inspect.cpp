#include "face/inspect.hpp"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "face/render.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

void InspectRequest::validate() const {
  if (modes < 1 || modes > 64) throw UsageError(fmt::format("--modes must be 1..64, not {}", modes));
}

void PreviewRequest::validate() const {
  if (frames < 1 || frames > 200) throw UsageError(fmt::format("--frames must be 1..200, not {}", frames));
  tracking.validate();
}

void paste(const ImageView& tile, int x, int y, RgbImage& sheet) {
  for (int row = 0; row < tile.height && y + row < sheet.height; ++row) {
    const int columns = std::min(tile.width, sheet.width - x);
    if (columns > 0) std::memcpy(sheet.at(x, y + row), tile.at(0, row), std::size_t(columns) * 3);
  }
}

void mark_point(RgbImage& image, double x, double y, int r, const std::array<std::uint8_t, 3>& colour) {
  const int cx = int(std::lround(x)), cy = int(std::lround(y));
  for (int py = cy - r; py <= cy + r; ++py)
    for (int px = cx - r; px <= cx + r; ++px)
      if (px >= 0 && py >= 0 && px < image.width && py < image.height) std::memcpy(image.at(px, py), colour.data(), 3);
}

void write_mode_sheet(const InspectRequest& request) {
  request.validate();
  ensure_not_an_input(request.output, {request.model});
  const AamModel model = AamModel::load(request.model);
  const int modes = int(std::min<Eigen::Index>(request.modes, model.parameter_count()));
  // Each tile is the reference frame with a margin, the face drawn at the model's typical lighting.
  const int margin = 8;
  const int tile_w = model.warp().width() + 2 * margin, tile_h = model.warp().height() + 2 * margin;
  RgbImage sheet(3 * tile_w, modes * tile_h, 255);
  FaceRenderer renderer(model);
  const Similarity place = model.reference_pose.then({1, 0, double(margin), double(margin)});
  for (int mode = 0; mode < modes; ++mode)
    for (int column = 0; column < 3; ++column) {
      Eigen::VectorXd c = Eigen::VectorXd::Zero(model.parameter_count());
      c(mode) = double(column - 1) * 3.0 * std::sqrt(model.combined_variances(mode));
      RgbImage tile(tile_w, tile_h, 96);
      renderer.draw(c, place, model.mean_gain, model.mean_bias, tile);
      paste(tile.view(), column * tile_w, mode * tile_h, sheet);
    }
  write_png(request.output, sheet.view());
}

void write_preview_sheet(const PreviewRequest& request) {
  request.validate();
  ensure_not_an_input(request.output, {request.video, request.model});
  const AamModel model = AamModel::load(request.model);
  const FaceTrack tracked = track_video(request.video, model, request.tracking);
  const std::size_t total = tracked.poses.size();
  const int rows = int(std::min<std::size_t>(std::size_t(request.frames), total));
  std::vector<std::size_t> chosen;
  for (int r = 0; r < rows; ++r) chosen.push_back(rows == 1 ? 0 : std::size_t(r) * (total - 1) / std::size_t(rows - 1));

  media::VideoDecoder decoder(request.video);
  const int w = decoder.width(), h = decoder.height();
  RgbImage sheet(3 * w, rows * h, 255);
  FaceRenderer renderer(model);
  media::VideoFrame frame;
  std::size_t next = 0;
  while (next < chosen.size() && decoder.next_frame(frame)) {
    if (std::size_t(frame.index) != chosen[next]) continue;
    const int y = int(next) * h;
    const ImageView original = view_of(frame);
    paste(original, 0, y, sheet);
    const FramePose& pose = tracked.poses[chosen[next]];
    RgbImage reconstruction = RgbImage::copy_of(original);
    renderer.draw(tracked.track.features.row(Eigen::Index(chosen[next])).transpose(), pose.pose, pose.gain, pose.bias,
                  reconstruction);
    paste(reconstruction.view(), w, y, sheet);
    RgbImage marked = RgbImage::copy_of(original);
    // Green where the face was found in this frame, red where the track only holds a lost face.
    const std::array<std::uint8_t, 3> colour =
        pose.found ? std::array<std::uint8_t, 3>{0, 255, 0} : std::array<std::uint8_t, 3>{255, 0, 0};
    const Points& points = renderer.last_points();
    for (Eigen::Index i = 0; i < points.rows(); ++i) mark_point(marked, points(i, 0), points(i, 1), 1, colour);
    paste(marked.view(), 2 * w, y, sheet);
    ++next;
  }
  write_png(request.output, sheet.view());
}

}  // namespace lipmotion::face
