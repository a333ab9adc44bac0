// The reconstruction's outputs: the contact labels per frame and the elevation map (stages.hpp).
#include <algorithm>
#include <cmath>

#include "stages.hpp"

namespace scenebot::scene::stages {

using Eigen::Vector2d;
using Eigen::Vector3d;

void write_labels(Context& x) {
  Reconstruction& r = x.r;
  const std::size_t nn = x.nn;
  r.labels.assign(nn, {});
  for (const Edge& e : r.edges) {
    if (e.pruned) continue;
    const std::size_t label = control::contact::label_index(static_cast<Link>(e.link), static_cast<Scene>(e.scene));
    for (int f = e.begin; f < e.end; ++f) r.labels[static_cast<std::size_t>(f)][label] = 1;
  }
}

void build_elevation(Context& x) {
  const SceneConfig& c = x.c;
  const Tracks& t = x.t;
  Reconstruction& r = x.r;
  Vector2d lo = Vector2d::Constant(1e9), hi = Vector2d::Constant(-1e9);
  for (const auto& pts : t.point) {
    for (const auto& q : pts) {
      lo = lo.cwiseMin(q.head<2>());
      hi = hi.cwiseMax(q.head<2>());
    }
  }
  for (const auto& box : r.terrain) {
    lo = lo.cwiseMin(box.min);
    hi = hi.cwiseMax(box.max);
  }
  lo -= Vector2d::Constant(0.5);
  hi += Vector2d::Constant(0.5);
  ElevationMap& em = r.elevation;
  em.resolution_m = c.resolution_m;
  em.origin = lo;
  em.nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / c.resolution_m));
  em.ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / c.resolution_m));
  em.height_m.assign(static_cast<std::size_t>(em.nx) * static_cast<std::size_t>(em.ny), 0.0f);
  for (int j = 0; j < em.ny; ++j) {
    for (int i = 0; i < em.nx; ++i) {
      const Vector2d centre = lo + c.resolution_m * Vector2d(i + 0.5, j + 0.5);
      float h = 0.0f;
      for (const auto& box : r.terrain) {
        if (inside_xy(box, centre)) h = std::max(h, static_cast<float>(box.top_m));
      }
      em.height_m[static_cast<std::size_t>(j * em.nx + i)] = h;
    }
  }
}

}  // namespace scenebot::scene::stages
