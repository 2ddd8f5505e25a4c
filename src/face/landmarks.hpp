// Landmark shapes and their files (docs/FORMATS.md, "Landmarks"): iBUG .pts for one image, .landmarks.csv for a
// video, and the paper's 23-point scheme as a selection of the iBUG 68 points.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/frame_rate.hpp"

namespace lipmotion::face {

// One point per row (x, y) in pixels; row-major so that the data is x0 y0 x1 y1 …, the layout
// the shape models use as a vector.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

inline Eigen::Map<Eigen::VectorXd> as_vector(Points& p) { return {p.data(), p.size()}; }
inline Eigen::Map<const Eigen::VectorXd> as_vector(const Points& p) { return {p.data(), p.size()}; }
Points points_from_vector(const Eigen::VectorXd& v);

// The paper's "eyes, mouth and jaw-line" points, as indices into iBUG 68 (docs/FORMATS.md, "Landmarks").
inline constexpr std::array<int, 23> kPaperPointIndices = {36, 39, 42, 45,                       // eye corners
                                                           48, 50, 51, 52, 54, 56, 57, 58,       // outer lip
                                                           62, 66,                               // inner lip
                                                           4,  5,  6,  7,  8,  9,  10, 11, 12};  // jaw line
inline constexpr int kIbugPointCount = 68;

// Which points a model uses: the paper's 23 or all 68.
enum class PointScheme { paper23, ibug68 };
int point_count(PointScheme scheme);
PointScheme scheme_for_point_count(int count);  // UsageError unless 23 or 68
// The scheme's points from a 68-point iBUG shape (a 23-point shape passes through for paper23).
Points select_scheme_points(const Points& shape, PointScheme scheme);
// The indices (into the scheme's points) of the outer eye corners (iBUG 36 and 45), whose
// distance normalises landmark errors.
std::array<int, 2> outer_eye_corners(PointScheme scheme);

Points read_pts(const std::filesystem::path& path);
std::string format_pts(const Points& points);
void write_pts(const std::filesystem::path& path, const Points& points);

// One row per frame of a video: `frame,t,x0,y0,…`. A frame without a face is written with
// empty coordinates so that no reader mistakes it for a position.
struct LandmarkTrack {
  FrameRate fps;
  std::vector<std::optional<Points>> frames;
};
void write_landmarks_csv(const std::filesystem::path& path, const LandmarkTrack& track);
LandmarkTrack read_landmarks_csv(const std::filesystem::path& path, FrameRate fps);

}  // namespace lipmotion::face
