#include "face/triangulation.hpp"

#include <algorithm>
#include <map>

#include "core/error.hpp"

namespace lipmotion::face {

double signed_double_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

namespace {

bool in_circumcircle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                     const Eigen::Vector2d& p) {
  // The classic determinant, for a triangle with positive orientation.
  const double ax = a.x() - p.x(), ay = a.y() - p.y();
  const double bx = b.x() - p.x(), by = b.y() - p.y();
  const double cx = c.x() - p.x(), cy = c.y() - p.y();
  const double det = (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
                     (cx * cx + cy * cy) * (ax * by - bx * ay);
  return det > 0;
}

}  // namespace

std::vector<Triangle> delaunay_triangulation(const Points& input) {
  const int n = int(input.rows());
  if (n < 3) throw Error("a triangulation needs at least three points");
  std::vector<Eigen::Vector2d> p(n + 3);
  for (int i = 0; i < n; ++i) p[i] = input.row(i).transpose();
  const Eigen::Vector2d lo = input.colwise().minCoeff().transpose(), hi = input.colwise().maxCoeff().transpose();
  const double span = std::max((hi - lo).maxCoeff(), 1e-9);
  const Eigen::Vector2d centre = (lo + hi) / 2;
  // A super-triangle far around every point; triangles touching it are dropped at the end.
  p[n] = centre + Eigen::Vector2d(-20 * span, -10 * span);
  p[n + 1] = centre + Eigen::Vector2d(20 * span, -10 * span);
  p[n + 2] = centre + Eigen::Vector2d(0, 20 * span);
  std::vector<Triangle> triangles{{n, n + 1, n + 2}};
  if (signed_double_area(p[n], p[n + 1], p[n + 2]) < 0) std::swap(triangles[0][1], triangles[0][2]);

  for (int i = 0; i < n; ++i) {
    std::vector<Triangle> kept;
    std::map<std::pair<int, int>, int> boundary;  // edges of the cavity, counted
    for (const Triangle& t : triangles) {
      if (in_circumcircle(p[t[0]], p[t[1]], p[t[2]], p[i])) {
        for (int e = 0; e < 3; ++e) {
          const int u = t[e], v = t[(e + 1) % 3];
          ++boundary[{std::min(u, v), std::max(u, v)}];
        }
      } else {
        kept.push_back(t);
      }
    }
    for (const auto& [edge, count] : boundary) {
      if (count != 1) continue;
      Triangle t{edge.first, edge.second, i};
      const double area = signed_double_area(p[t[0]], p[t[1]], p[t[2]]);
      if (area == 0) continue;
      if (area < 0) std::swap(t[0], t[1]);
      kept.push_back(t);
    }
    triangles = std::move(kept);
  }
  std::vector<Triangle> result;
  for (const Triangle& t : triangles)
    if (t[0] < n && t[1] < n && t[2] < n) result.push_back(t);
  if (result.empty()) throw Error("the points are collinear: no triangulation");
  std::sort(result.begin(), result.end());
  return result;
}

}  // namespace lipmotion::face
