// The reconstruction's terrain edges: a key link at rest in the world (stages.hpp).
#include <algorithm>
#include <cmath>

#include "stages.hpp"

namespace scenebot::scene::stages {

using Eigen::Vector2d;
using Eigen::Vector3d;

void add_terrain_edges(Context& x, int l) {
  const SceneConfig& c = x.c;
  const int n = x.n;
  const auto& p = x.p;
  const auto& speed = x.speed;
  const auto& accel = x.accel;
  const auto& sole_z = x.sole_z;
  const auto& com_off_soles = x.com_off_soles;
  const Tracks& t = x.t;
  Reconstruction& r = x.r;
  const int window = std::max(1, static_cast<int>(c.support_window_s * x.fps));
  const auto ll = static_cast<std::size_t>(l);
  const bool foot = l == kLeftFoot || l == kRightFoot;
  auto supported = [&](int f) {
    if (x.in_grasp(l, f)) return false;
    if (foot) {  // at its lowest height nearby: a heel-off or a held-up foot is no contact
      double lowest = p[ll][static_cast<std::size_t>(f)].z();
      for (int k = std::max(0, f - window); k <= std::min(n - 1, f + window); ++k)
        lowest = std::min(lowest, p[ll][static_cast<std::size_t>(k)].z());
      return p[ll][static_cast<std::size_t>(f)].z() - lowest < c.support_tolerance_m;
    }
    if (l == kPelvisLink) {  // sitting: the pelvis low over the feet and behind them (a squat is above them), or
      const auto ff = static_cast<std::size_t>(f);  // the body's weight behind the soles (the seat holds it up)
      const Vector2d feet = 0.5 * (p[kLeftFoot][ff].head<2>() + p[kRightFoot][ff].head<2>());
      return p[ll][ff].z() - sole_z[ff] < c.seat_max_pelvis_over_feet_m &&
             ((p[ll][ff].head<2>() - feet).norm() > c.seat_min_pelvis_behind_feet_m ||
              com_off_soles[ff] > c.seat_min_com_off_feet_m);
    }
    return true;
  };
  const auto spans = intervals(
      n, x.min_frames,
      [&](int f) {
        const auto ff = static_cast<std::size_t>(f);
        return speed[ll][ff] < c.contact_speed_m_s && accel[ll][ff] < c.contact_accel_m_s2 && supported(f);
      },
      [&](int f) { return speed[ll][static_cast<std::size_t>(f)] < c.release_speed_m_s && supported(f); });
  for (const auto& [b, e] : spans) {
    Edge edge;
    edge.link = l;
    edge.scene = kTerrain;
    edge.begin = b;
    edge.end = e;
    edge.position_w = mean_point(p[ll], b, e);
    if (foot) {
      // a foot rests on its lowest point (on its toes, the sole centre is higher; kneeling, the
      // top of the foot is lowest)
      double z = 0;
      for (int f = b; f < e; ++f) z += t.foot_lowest[static_cast<std::size_t>(f)][l == kLeftFoot ? 0 : 1];
      edge.position_w.z() = z / (e - b);
    }
    if (l == kLeftWrist || l == kRightWrist) {
      // a still hand is a support only while the body moves relative to it (a hanging arm is not)
      double travel = 0;
      const Vector3d p0 = p[kPelvisLink][static_cast<std::size_t>(b)];
      for (int f = b; f < e; ++f) travel = std::max(travel, (p[kPelvisLink][static_cast<std::size_t>(f)] - p0).norm());
      // (a hand at rest on a plateau's top is on it, whatever the body does)
      if (travel < c.hand_support_body_travel_m && x.plateau_under_hand(edge.position_w) < 0) continue;
    }
    if (edge.position_w.z() < (l == kPelvisLink ? c.seat_min_height_m : c.ground_height_m)) continue;  // the floor
    edge.still_begin = b;
    edge.still_end = e;
    if (foot) {
      // On its toes or heel: a foot that pivots on an edge before it lifts (or lands on its
      // toes) still stands there while its sole centre stays over the contact's square and its
      // highest sole corner within approach_depth of the contact's height.
      const std::size_t side = l == kLeftFoot ? 0 : 1;
      auto pivots = [&](int f) {
        const auto ff = static_cast<std::size_t>(f);
        if ((p[ll][ff] - edge.position_w).head<2>().cwiseAbs().maxCoeff() > 0.5 * c.foot_patch_m) return false;
        double top = -1e9;
        for (const Vector3d& k : t.sole_corners[ff][side]) top = std::max(top, k.z());
        return std::abs(top - edge.position_w.z()) < c.approach_depth_m;
      };
      while (edge.end < n && pivots(edge.end)) ++edge.end;
      while (edge.begin > 0 && pivots(edge.begin - 1)) --edge.begin;
    }
    r.edges.push_back(edge);
  }
}

}  // namespace scenebot::scene::stages
