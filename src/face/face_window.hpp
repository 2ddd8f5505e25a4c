// Large faces seen at the model's own size. The model samples its texture at one image pixel per
// reference pixel; a face two or three times larger (720p, 1080p video) would be read with gaps
// between the samples (aliasing: the texture changes with sub-pixel motion) and its whole frame
// converted for nothing. A FaceWindow is the region around the face scaled down by the whole
// factor that brings the face nearest the model's size, each pixel the mean of a block of the
// image's; faces already near the model's size are read from the image itself. The model is
// built and fitted through the same windows, so its textures are those the fit sees.
#pragma once

#include "face/image.hpp"
#include "face/landmarks.hpp"
#include "face/procrustes.hpp"

namespace lipmotion::face {

// The whole factor by which to scale down an image where the face is `ratio` times the model's
// size: the nearest (1 below 1.5).
int window_factor(double ratio);

class FaceWindow {
 public:
  // Frames the face whose points are `points` (image pixels), `ratio` times the model's size,
  // with half its size around it for the motion to the next frame. The view stays valid until the
  // next call and while `image` lives.
  void frame(const ImageView& image, const Points& points, double ratio);
  const ImageView& view() const { return view_; }
  int factor() const { return factor_; }
  // Window pixels -> image pixels, and back.
  const Similarity& to_image() const { return to_image_; }
  Similarity to_window() const { return to_image_.inverse(); }

 private:
  RgbImage scaled_;  // reused: reframing allocates only when the window grows
  ImageView view_;
  int factor_ = 1;
  Similarity to_image_;
};

// The region [left, left + width) x [top, top + height) of `image` scaled down by `factor` into
// `out` (each pixel the mean of a factor x factor block; the last incomplete blocks are dropped).
// Reuses `out`'s storage.
void downscale_region(const ImageView& image, int left, int top, int width, int height, int factor, RgbImage& out);

}  // namespace lipmotion::face
