#pragma once
// Support polygons: the convex hull of contact points and a point's signed distance to it.
// Private to trainer/scene (the reconstruction's seats, the reference check).

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <vector>

namespace scenebot::scene {

using Vector2d = Eigen::Vector2d;

inline double cross(const Vector2d& o, const Vector2d& a, const Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

/// Convex hull, counter-clockwise (Andrew's monotone chain); collinear points dropped.
inline std::vector<Vector2d> convex_hull(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(),
            [](const Vector2d& a, const Vector2d& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (p.size() < 3) return p;
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

inline double segment_distance(const Vector2d& q, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + t * ab)).norm();
}

/// Signed distance from `q` to the convex polygon `hull` (> 0 outside); a hull of one or two
/// points (a point or a line of support) has no inside.
inline double signed_distance(const Vector2d& q, const std::vector<Vector2d>& hull) {
  if (hull.size() == 1) return (q - hull[0]).norm();
  double d = std::numeric_limits<double>::infinity();
  bool inside = hull.size() >= 3;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector2d& a = hull[i];
    const Vector2d& b = hull[(i + 1) % hull.size()];
    d = std::min(d, segment_distance(q, a, b));
    if (cross(a, b, q) < 0) inside = false;
  }
  return inside ? -d : d;
}

}  // namespace scenebot::scene
