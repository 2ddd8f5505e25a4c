#include "export/mouth_geometry.hpp"

#include <algorithm>
#include <iterator>

#include "core/error.hpp"

namespace lipmotion::exports {
namespace {

// The row of iBUG point `ibug` among the scheme's points.
Eigen::Index row_of(int ibug, face::PointScheme scheme) {
  if (scheme == face::PointScheme::ibug68) return ibug;
  const auto& paper = face::kPaperPointIndices;
  return std::distance(paper.begin(), std::find(paper.begin(), paper.end(), ibug));
}

}  // namespace

double& MouthMeasures::operator[](std::size_t i) {
  double* fields[kCount] = {&opening,           &width,
                            &outer_height,      &upper_lip,
                            &lower_lip,         &corner_lift_left,
                            &corner_lift_right, &upper_raise_left,
                            &upper_raise_right, &lower_drop_left,
                            &lower_drop_right};
  return *fields[i];
}

MouthMeasures measure_mouth(const face::Points& points, face::PointScheme scheme) {
  if (points.rows() != face::point_count(scheme))
    throw Error("measure_mouth: the points are not of the face model's scheme");
  const auto at = [&](int ibug) -> Eigen::Vector2d { return points.row(row_of(ibug, scheme)).transpose(); };
  const Eigen::Vector2d right_eye = at(36), left_eye = at(45);
  const Eigen::Vector2d across = left_eye - right_eye;
  const double eye_distance = across.norm();
  if (!(eye_distance > 0)) throw Error("the face's eye corners coincide: no mouth to measure");
  // The face's frame: x along the eyes, y down the face (image y points down), unit = the eyes' distance.
  const Eigen::Vector2d x_axis = across / eye_distance;
  const Eigen::Vector2d y_axis(-x_axis.y(), x_axis.x());
  const Eigen::Vector2d origin = 0.5 * (right_eye + left_eye);
  const auto down = [&](int ibug) { return (at(ibug) - origin).dot(y_axis) / eye_distance; };

  MouthMeasures m;
  m.opening = down(66) - down(62);
  m.width = (at(54) - at(48)).norm() / eye_distance;
  m.outer_height = down(57) - down(51);
  m.upper_lip = down(62) - down(51);
  m.lower_lip = down(57) - down(66);
  const double centre_line = 0.5 * (down(51) + down(57));
  m.corner_lift_left = centre_line - down(54);
  m.corner_lift_right = centre_line - down(48);
  m.upper_raise_left = down(54) - down(52);
  m.upper_raise_right = down(48) - down(50);
  m.lower_drop_left = down(56) - down(54);
  m.lower_drop_right = down(58) - down(48);
  return m;
}

}  // namespace lipmotion::exports
