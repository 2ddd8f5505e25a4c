// Pictures for people who would rather look than read: the model's mean face and its leading
// combined modes at ±3 standard deviations (`aam inspect`), and a preview sheet of a tracked
// video, frame by frame: the original, the model's reconstruction over it, and the fitted
// landmarks (`aam preview`).
#pragma once

#include <array>
#include <filesystem>

#include "face/aam_model.hpp"
#include "face/tracker.hpp"

namespace lipmotion::face {

struct InspectRequest {
  std::filesystem::path model, output;
  int modes = 5;  // rows: one per leading combined mode
  void validate() const;
};
void write_mode_sheet(const InspectRequest& request);

struct PreviewRequest {
  std::filesystem::path video, model, output;
  int frames = 6;  // rows: frames evenly spread over the video
  TrackOptions tracking;
  void validate() const;
};
void write_preview_sheet(const PreviewRequest& request);

// Pastes `tile` into `sheet` with its top-left corner at (x, y).
void paste(const ImageView& tile, int x, int y, RgbImage& sheet);
// A filled square of side 2r+1 around (x, y), clipped to the image.
void mark_point(RgbImage& image, double x, double y, int r, const std::array<std::uint8_t, 3>& colour);

}  // namespace lipmotion::face
