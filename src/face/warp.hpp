// The piecewise-affine warp between the model's reference frame (the mean shape, in pixels) and a
// shape in an image. Everything that depends only on the reference frame is tabulated once: which
// reference pixels the texture holds, the triangle each belongs to and its barycentric position.
#pragma once

#include <vector>

#include "face/image.hpp"
#include "face/landmarks.hpp"
#include "face/triangulation.hpp"

namespace lipmotion::face {

class PiecewiseAffineWarp {
 public:
  PiecewiseAffineWarp() = default;
  // `reference` holds the mesh vertices in reference-frame pixels (all at least one pixel from
  // the origin); the frame is just large enough to hold them.
  PiecewiseAffineWarp(Points reference, std::vector<Triangle> triangles);

  int width() const { return width_; }
  int height() const { return height_; }
  const Points& reference() const { return reference_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  // Texture pixels, grouped by triangle: pixels [triangle_begin(t), triangle_begin(t + 1)).
  int pixel_count() const { return int(pixel_x_.size()); }
  int pixel_x(int k) const { return int(pixel_x_[k]); }
  int pixel_y(int k) const { return int(pixel_y_[k]); }
  int triangle_begin(int t) const { return triangle_begin_[t]; }
  const Eigen::Vector3f& barycentric(int k) const { return barycentric_[k]; }
  // Index of the texture pixel at (x, y) of the reference frame, or -1 outside the mesh.
  int pixel_index(int x, int y) const { return index_of_[std::size_t(y) * width_ + x]; }
  // The triangles that use each vertex.
  const std::vector<std::vector<int>>& triangles_of_vertex() const { return triangles_of_vertex_; }

  // Samples the image under the mesh placed at `vertices` (image pixels) into `texture`
  // (pixel_count() * 3 values, RGB interleaved, 0..255).
  void sample(const ImageView& image, const Points& vertices, float* texture) const;

  // Scratch space for draw(): the texture spread over the whole reference frame.
  struct DrawBuffer {
    std::vector<float> dense;
  };
  // Draws `texture` into `target` with the mesh placed at `vertices` (image pixels). Only pixels
  // inside the mesh change.
  void draw(const float* texture, const Points& vertices, RgbImage& target, DrawBuffer& buffer) const;
  // The texture over the whole reference frame, one ring of pixels around the mesh filled from
  // their neighbours so that bilinear reads at the edge see texture (dense: width*height*3).
  void spread(const float* texture, std::vector<float>& dense) const;

 private:
  Points reference_;
  std::vector<Triangle> triangles_;
  int width_ = 0, height_ = 0;
  std::vector<float> pixel_x_, pixel_y_;
  std::vector<int> triangle_begin_;
  std::vector<Eigen::Vector3f> barycentric_;
  std::vector<int> index_of_;
  std::vector<std::pair<int, int>> ring_;  // (outside pixel, inside neighbour), dense indices
  std::vector<std::vector<int>> triangles_of_vertex_;
};

// The affine map (2x3) that takes triangle (r0, r1, r2) to (d0, d1, d2).
Eigen::Matrix<double, 2, 3> triangle_affine(const Eigen::Vector2d& r0, const Eigen::Vector2d& r1,
                                            const Eigen::Vector2d& r2, const Eigen::Vector2d& d0,
                                            const Eigen::Vector2d& d1, const Eigen::Vector2d& d2);

}  // namespace lipmotion::face
