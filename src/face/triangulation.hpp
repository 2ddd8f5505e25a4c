// Delaunay triangulation of a point set (Bowyer–Watson), for the mean shape's warp mesh.
#pragma once

#include <array>
#include <vector>

#include "face/landmarks.hpp"

namespace lipmotion::face {

using Triangle = std::array<int, 3>;  // vertex indices, counter-clockwise in image coordinates

// Every triangle of the Delaunay triangulation of `points` (at least 3, not all collinear).
std::vector<Triangle> delaunay_triangulation(const Points& points);

// Twice the signed area: positive when a, b, c turn the same way as the triangles above.
double signed_double_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c);

}  // namespace lipmotion::face
