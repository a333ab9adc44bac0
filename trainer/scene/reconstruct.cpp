// Hindsight scene reconstruction: interaction graph, terrain, object, labels (see scene.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "polygon.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "tracks.hpp"

namespace scenebot::scene {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// The robot's body for the carried object to clear: its capsule and sphere collision geoms but
// the hands, wrists and feet (which touch things by design).
std::vector<int> body_geoms(const mjModel* m) {
  std::vector<int> out;
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    const std::string_view n = name ? name : "";
    if (!n.ends_with("_collision") || n.find("wrist") != n.npos || n.find("hand") != n.npos || n.find("foot") != n.npos)
      continue;
    if (m->geom_type[g] == mjGEOM_SPHERE || m->geom_type[g] == mjGEOM_CAPSULE) out.push_back(g);
  }
  return out;
}

// Those geoms as spheres (world frame) at frame `f`, each capsule as 5.
std::vector<std::pair<Vector3d, double>> body_spheres(const mjModel* m, mjData* d, const std::vector<int>& geoms,
                                                      const motion::RobotMotion& motion, int f) {
  sim::set_qpos(m, d, motion, f);
  mj_kinematics(m, d);
  std::vector<std::pair<Vector3d, double>> out;
  for (int g : geoms) {
    const Vector3d c(d->geom_xpos + 3 * g);
    const double r = m->geom_size[3 * g];
    if (m->geom_type[g] == mjGEOM_SPHERE) {
      out.emplace_back(c, r);
    } else {
      const Vector3d axis(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5], d->geom_xmat[9 * g + 8]);  // local z
      for (int k = -2; k <= 2; ++k) out.emplace_back(c + (0.5 * k) * m->geom_size[3 * g + 1] * axis, r);
    }
  }
  return out;
}

// Speed and acceleration of a track by central differences.
void derivatives(const std::vector<Vector3d>& p, double fps, std::vector<double>& speed, std::vector<double>& accel) {
  const int n = static_cast<int>(p.size());
  speed.assign(p.size(), 0.0);
  accel.assign(p.size(), 0.0);
  for (int f = 0; f < n; ++f) {
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    const auto fa = static_cast<std::size_t>(a), fb = static_cast<std::size_t>(b), ff = static_cast<std::size_t>(f);
    if (b > a) speed[ff] = (p[fb] - p[fa]).norm() * fps / (b - a);
    if (f > 0 && f < n - 1) accel[ff] = (p[fb] - 2 * p[ff] + p[fa]).norm() * fps * fps;
  }
}

// Intervals where a predicate holds with hysteresis: enters on `enter`, stays while `stay`.
template <class Enter, class Stay>
std::vector<std::pair<int, int>> intervals(int n, int min_frames, Enter enter, Stay stay) {
  std::vector<std::pair<int, int>> out;
  int f = 0;
  while (f < n) {
    if (!enter(f)) {
      ++f;
      continue;
    }
    int e = f + 1;
    while (e < n && stay(e)) ++e;
    if (e - f >= min_frames) out.emplace_back(f, e);
    f = e;
  }
  return out;
}

Vector3d mean_point(const std::vector<Vector3d>& p, int b, int e) {
  Vector3d s = Vector3d::Zero();
  for (int f = b; f < e; ++f) s += p[static_cast<std::size_t>(f)];
  return s / std::max(1, e - b);
}

bool inside_xy(const TerrainBox& box, const Vector2d& p, double margin = 0.0) {
  return p.x() > box.min.x() - margin && p.x() < box.max.x() + margin && p.y() > box.min.y() - margin &&
         p.y() < box.max.y() + margin;
}

}  // namespace

double ElevationMap::at(double x, double y) const {
  const int i = static_cast<int>(std::floor((x - origin.x()) / resolution_m));
  const int j = static_cast<int>(std::floor((y - origin.y()) / resolution_m));
  if (i < 0 || j < 0 || i >= nx || j >= ny) return 0.0;
  return height_m[static_cast<std::size_t>(j * nx + i)];
}

void validate(const SceneConfig& c) {
  auto demand = [](bool ok, const std::string& rule) {
    if (!ok) throw std::invalid_argument("scene config: " + rule);
  };
  const std::pair<double, const char*> positive[] = {{c.contact_speed_m_s, "contact_speed_m_s"},
                                                     {c.contact_accel_m_s2, "contact_accel_m_s2"},
                                                     {c.min_contact_s, "min_contact_s"},
                                                     {c.support_window_s, "support_window_s"},
                                                     {c.support_tolerance_m, "support_tolerance_m"},
                                                     {c.foot_patch_m, "foot_patch_m"},
                                                     {c.hand_patch_m, "hand_patch_m"},
                                                     {c.seat_patch_m, "seat_patch_m"},
                                                     {c.merge_height_m, "merge_height_m"},
                                                     {c.resolution_m, "resolution_m"},
                                                     {c.grasp_min_s, "grasp_min_s"},
                                                     {c.grasp_separation_min_m, "grasp_separation_min_m"},
                                                     {c.grasp_separation_tolerance_m, "grasp_separation_tolerance_m"},
                                                     {c.friction, "friction"},
                                                     {c.object_mass_kg, "object_mass_kg"},
                                                     {c.object_depth_m, "object_depth_m"},
                                                     {c.object_max_height_m, "object_max_height_m"}};
  for (const auto& [v, name] : positive)
    demand(std::isfinite(v) && v > 0, std::string(name) + " must be > 0 (is " + std::to_string(v) + ")");
  const std::pair<double, const char*> non_negative[] = {
      {c.ground_height_m, "ground_height_m"},
      {c.merge_gap_m, "merge_gap_m"},
      {c.carve_margin_m, "carve_margin_m"},
      {c.approach_s, "approach_s"},
      {c.approach_depth_m, "approach_depth_m"},
      {c.hand_support_body_travel_m, "hand_support_body_travel_m"},
      {c.grasp_min_travel_m, "grasp_min_travel_m"},
      {c.grasp_min_lift_m, "grasp_min_lift_m"},
      {c.object_min_aspect, "object_min_aspect"},
      {c.seat_min_height_m, "seat_min_height_m"},
      {c.seat_max_pelvis_over_feet_m, "seat_max_pelvis_over_feet_m"},
      {c.seat_min_pelvis_behind_feet_m, "seat_min_pelvis_behind_feet_m"},
      {c.seat_min_com_off_feet_m, "seat_min_com_off_feet_m"}};
  for (const auto& [v, name] : non_negative)
    demand(std::isfinite(v) && v >= 0, std::string(name) + " must be >= 0 (is " + std::to_string(v) + ")");
  demand(c.release_speed_m_s >= c.contact_speed_m_s, "release_speed_m_s must be >= contact_speed_m_s (the hysteresis)");
  demand(c.grasp_separation_max_m > c.grasp_separation_min_m,
         "grasp_separation_max_m must be > grasp_separation_min_m");
  demand(c.object_max_height_m >= 0.1, "object_max_height_m must be >= 0.1 (the shortest object rebuilt)");
  demand(c.seat_min_height_m >= c.ground_height_m,
         "seat_min_height_m must be >= ground_height_m (a seat above the floor)");
  demand(c.carve_margin_m < 0.5 * c.hand_patch_m,
         "carve_margin_m must be < hand_patch_m / 2 (a cut must leave a plateau)");
}

Reconstruction reconstruct(const mjModel* m, const motion::RobotMotion& motion, const SceneConfig& c) {
  const auto wall0 = std::chrono::steady_clock::now();
  validate(c);
  motion.validate("reconstruct");
  if (motion.num_frames() < 2) throw std::invalid_argument("reconstruct: the motion has fewer than 2 frames");
  const int n = motion.num_frames();
  const auto nn = static_cast<std::size_t>(n);
  const double fps = motion.fps;
  const int min_frames = std::max(2, static_cast<int>(std::lround(c.min_contact_s * fps)));
  const Tracks t = track(m, motion);

  Reconstruction r;
  r.fps = fps;
  r.frames = n;
  r.link_points = t.point;

  std::array<std::vector<Vector3d>, kNumLinks> p;
  std::array<std::vector<double>, kNumLinks> speed, accel;
  for (int l = 0; l < kNumLinks; ++l) {
    const auto ll = static_cast<std::size_t>(l);
    p[ll].resize(nn);
    for (std::size_t f = 0; f < nn; ++f) p[ll][f] = t.point[f][ll];
    derivatives(p[ll], fps, speed[ll], accel[ll]);
  }
  std::vector<double> sole_z(nn);
  for (std::size_t f = 0; f < nn; ++f) sole_z[f] = std::min(p[kLeftFoot][f].z(), p[kRightFoot][f].z());
  // how far the centre of mass is off the polygon of both soles (> 0: outside; a seat holds it up)
  std::vector<double> com_off_soles(nn);
  for (std::size_t f = 0; f < nn; ++f) {
    std::vector<Vector2d> soles;
    for (const auto& foot_corners : t.sole_corners[f]) {
      for (const Vector3d& q : foot_corners) soles.push_back(q.head<2>());
    }
    com_off_soles[f] = signed_distance(t.com[f].head<2>(), convex_hull(soles));
  }

  auto in_grasp = [&](int link, int f) {
    return r.object.has_value() && (link == kLeftWrist || link == kRightWrist) && f >= r.object->grasp_begin &&
           f < r.object->grasp_end;
  };

  // A hand point on a plateau's top: over its footprint (5 cm margin: a hand grips the edge) and
  // from approach_depth below the top (pressing into it) to a palm radius plus ground_height above.
  const double palm = m->geom_size[3 * sim::require_id(m, mjOBJ_GEOM, "left_hand_collision")];
  auto plateau_under_hand = [&](const Vector3d& q) {
    for (std::size_t b = 0; b < r.terrain.size(); ++b) {
      const TerrainBox& box = r.terrain[b];
      if (inside_xy(box, q.head<2>(), 0.05) && q.z() > box.top_m - c.approach_depth_m &&
          q.z() < box.top_m + palm + c.ground_height_m) {
        return static_cast<int>(b);
      }
    }
    return -1;
  };

  // --- terrain edges: a link at rest in the world ---------------------------------------------
  const int window = std::max(1, static_cast<int>(c.support_window_s * fps));
  auto add_terrain_edges = [&](int l) {
    const auto ll = static_cast<std::size_t>(l);
    const bool foot = l == kLeftFoot || l == kRightFoot;
    auto supported = [&](int f) {
      if (in_grasp(l, f)) return false;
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
        n, min_frames,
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
        for (int f = b; f < e; ++f)
          travel = std::max(travel, (p[kPelvisLink][static_cast<std::size_t>(f)] - p0).norm());
        // (a hand at rest on a plateau's top is on it, whatever the body does)
        if (travel < c.hand_support_body_travel_m && plateau_under_hand(edge.position_w) < 0) continue;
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
  };

  // feet and seats first: their plateaus decide whether hands press on terrain or hold an object
  for (int l : {kLeftFoot, kRightFoot, kPelvisLink}) add_terrain_edges(l);

  // --- terrain: a square plateau per terrain edge, similar neighbours merged --------------------
  // Plateaus come from feet and seats; a hand's height depends on arm proportions the retarget
  // cannot match, so a hand only labels a contact on a plateau the feet or pelvis built.
  auto is_hand = [](int link) { return link == kLeftWrist || link == kRightWrist; };
  std::vector<int> terrain_edges;
  for (int i = 0; i < static_cast<int>(r.edges.size()); ++i) {
    const Edge& e = r.edges[static_cast<std::size_t>(i)];
    if (e.scene == kTerrain && !e.pruned && !is_hand(e.link)) terrain_edges.push_back(i);
  }
  auto patch = [&](const Edge& e) {
    return e.link == kPelvisLink ? c.seat_patch_m
                                 : (e.link == kLeftFoot || e.link == kRightFoot ? c.foot_patch_m : c.hand_patch_m);
  };
  std::vector<int> parent(terrain_edges.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int i) {
    return parent[static_cast<std::size_t>(i)] == i
               ? i
               : parent[static_cast<std::size_t>(i)] = root(parent[static_cast<std::size_t>(i)]);
  };
  for (std::size_t i = 0; i < terrain_edges.size(); ++i) {
    for (std::size_t j = i + 1; j < terrain_edges.size(); ++j) {
      const Edge& a = r.edges[static_cast<std::size_t>(terrain_edges[i])];
      const Edge& b = r.edges[static_cast<std::size_t>(terrain_edges[j])];
      if ((a.link == kPelvisLink) != (b.link == kPelvisLink)) continue;  // a seat is its own box
      const double gap =
          (a.position_w.head<2>() - b.position_w.head<2>()).cwiseAbs().maxCoeff() - 0.5 * (patch(a) + patch(b));
      if (std::abs(a.position_w.z() - b.position_w.z()) < c.merge_height_m && gap < c.merge_gap_m) {
        parent[static_cast<std::size_t>(root(static_cast<int>(i)))] = root(static_cast<int>(j));
      }
    }
  }
  std::vector<int> box_of(terrain_edges.size(), -1);
  for (std::size_t i = 0; i < terrain_edges.size(); ++i) {
    const int rt = root(static_cast<int>(i));
    if (box_of[static_cast<std::size_t>(rt)] < 0) {
      box_of[static_cast<std::size_t>(rt)] = static_cast<int>(r.terrain.size());
      r.terrain.emplace_back();
      r.terrain.back().min = Vector2d::Constant(1e9);
      r.terrain.back().max = Vector2d::Constant(-1e9);
    }
    TerrainBox& box = r.terrain[static_cast<std::size_t>(box_of[static_cast<std::size_t>(rt)])];
    const Edge& e = r.edges[static_cast<std::size_t>(terrain_edges[i])];
    const double half = 0.5 * patch(e);
    box.min = box.min.cwiseMin(e.position_w.head<2>() - Vector2d::Constant(half));
    box.max = box.max.cwiseMax(e.position_w.head<2>() + Vector2d::Constant(half));
    box.seat = e.link == kPelvisLink;
    box.edges.push_back(terrain_edges[i]);
  }
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    TerrainBox& box = r.terrain[b];
    std::vector<double> tops;
    for (int ei : box.edges) tops.push_back(r.edges[static_cast<std::size_t>(ei)].position_w.z());
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
    for (int ei : box.edges) r.edges[static_cast<std::size_t>(ei)].support = static_cast<int>(b);
  }

  // --- object: both hands hold their distance while the pair travels ------------------------
  std::vector<double> separation(nn);
  for (std::size_t f = 0; f < nn; ++f) separation[f] = (p[kLeftWrist][f] - p[kRightWrist][f]).norm();
  const int grasp_min = std::max(2, static_cast<int>(std::lround(c.grasp_min_s * fps)));
  std::vector<std::pair<int, int>> grasps;
  for (int f = 0; f < n;) {
    const double s0 = separation[static_cast<std::size_t>(f)];
    if (s0 < c.grasp_separation_min_m || s0 > c.grasp_separation_max_m) {
      ++f;
      continue;
    }
    // grow while the separation stays within tolerance of its running median-ish anchor
    int e = f + 1;
    double lo = s0, hi = s0;
    while (e < n) {
      const double s = separation[static_cast<std::size_t>(e)];
      if (std::max(hi, s) - std::min(lo, s) > c.grasp_separation_tolerance_m) break;
      lo = std::min(lo, s);
      hi = std::max(hi, s);
      ++e;
    }
    if (e - f >= grasp_min) {
      std::vector<Vector3d> mid(static_cast<std::size_t>(e - f));
      for (int k = f; k < e; ++k)
        mid[static_cast<std::size_t>(k - f)] =
            0.5 * (p[kLeftWrist][static_cast<std::size_t>(k)] + p[kRightWrist][static_cast<std::size_t>(k)]);
      double travel = 0, lift = 0;
      for (const auto& q : mid) {
        travel = std::max(travel, (q - mid.front()).norm());
        lift = std::max(lift, q.z() - mid.front().z());
      }
      // carried: it travels and is lifted (hands sliding over a box top do neither much)
      if (travel >= c.grasp_min_travel_m && lift >= c.grasp_min_lift_m) grasps.emplace_back(f, e);
      f = e;
    } else {
      ++f;
    }
  }
  // keep the longest grasp as the object (one rigid object per clip)
  std::optional<std::pair<int, int>> grasp;
  for (const auto& g : grasps) {
    if (!grasp || g.second - g.first > grasp->second - grasp->first) grasp = g;
  }
  if (grasp) {
    const auto [held, ge] = *grasp;  // the hands keep their span from `held`
    // Force closure: the hands closed in on the object along the line between them (by at least
    // 2 cm over the 0.8 s before the grasp), so their contact normals oppose within the friction
    // cone. The retarget does not track hand orientation, so the normal is read from that
    // approach. Hands that keep their distance all along (arms swinging while walking, a body
    // moving as one) or come down from above press nothing together and hold no object.
    const double cone = std::atan(c.friction);
    const int k0 = std::max(0, held - static_cast<int>(0.8 * fps));
    const auto fb = static_cast<std::size_t>(held), f0 = static_cast<std::size_t>(k0);
    const Vector3d sep_now = p[kLeftWrist][fb] - p[kRightWrist][fb];
    const Vector3d closing = (p[kLeftWrist][f0] - p[kRightWrist][f0]) - sep_now;  // how far the hands came together
    const bool closure = closing.norm() >= 0.02 &&
                         std::acos(std::clamp(closing.normalized().dot(sep_now.normalized()), -1.0, 1.0)) < cone;
    // The hands took it where they reached it: the lowest their midpoint came in the second before
    // they kept their span (a span still settling as the lift begins is found late, mid-lift).
    auto mid_at = [&](int f) {
      return 0.5 * (p[kLeftWrist][static_cast<std::size_t>(f)] + p[kRightWrist][static_cast<std::size_t>(f)]);
    };
    int gb = held;
    for (int f = std::max(0, held - static_cast<int>(fps)); f < held; ++f) {
      if (mid_at(f).z() < mid_at(gb).z()) gb = f;
    }
    // it rested on the support of the feet there, its bottom on it; hands that took it within
    // ground_height of that support were on the floor (pushing off it), not on an object's sides
    const double support_z = std::max(0.0, sole_z[static_cast<std::size_t>(gb)]);
    const double rest_z = mid_at(gb).z();
    const bool off_floor = rest_z - support_z >= c.ground_height_m;
    // Hands on terrain are terrain: a hand at rest on the top of a plateau the feet stand on
    // (pressing on a box to climb it), or one still in the world while the other moves (no
    // common rigid motion), for min_contact_s within the grasp, holds no object.
    int on_plateau = 0, apart = 0;
    for (int f = gb; f < ge; ++f) {
      const auto ff = static_cast<std::size_t>(f);
      for (int h : {kLeftWrist, kRightWrist}) {
        const auto hh = static_cast<std::size_t>(h),
                   other = static_cast<std::size_t>(h == kLeftWrist ? kRightWrist : kLeftWrist);
        if (speed[hh][ff] < c.release_speed_m_s && plateau_under_hand(p[hh][ff]) >= 0) {
          ++on_plateau;
          break;
        }
        if (speed[hh][ff] < c.contact_speed_m_s && speed[other][ff] > c.release_speed_m_s) {
          ++apart;
          break;
        }
      }
    }
    const bool pressing = on_plateau >= min_frames;
    const bool rigid = apart < min_frames;
    for (int h = 0; h < 2; ++h) {
      Edge e;
      e.link = h == 0 ? kLeftWrist : kRightWrist;
      e.scene = kObject;
      e.begin = gb;
      e.still_begin = held;
      e.end = e.still_end = ge;
      e.position_w = mean_point(p[static_cast<std::size_t>(e.link)], gb, ge);
      if (!closure) {
        e.pruned = true;
        e.prune_reason = "no force closure: the hands did not close in on each other within the friction cone";
      } else if (!off_floor) {
        e.pruned = true;
        e.prune_reason = "the hands were on the floor (pushing off it), not on an object's sides";
      } else if (pressing) {
        e.pruned = true;
        e.prune_reason = "the hands rest on the top of a plateau the feet stand on (pressing on terrain, " +
                         std::to_string(on_plateau) + " frames), not on an object's sides";
      } else if (!rigid) {
        e.pruned = true;
        e.prune_reason = "one hand is still in the world while the other moves (" + std::to_string(apart) +
                         " frames): they move no object as one rigid body";
      }
      r.edges.push_back(e);
    }
    if (closure && off_floor && !pressing && rigid) {
      ObjectModel obj;
      obj.grasp_begin = gb;
      obj.grasp_end = ge;
      obj.mass_kg = c.object_mass_kg;
      std::vector<double> seps(separation.begin() + held, separation.begin() + ge);
      std::nth_element(seps.begin(), seps.begin() + static_cast<long>(seps.size() / 2), seps.end());
      // its side faces at the palms: the hand points are on the hands' capsule axes
      const double width = std::max(0.05, seps[seps.size() / 2] - 2 * palm);
      // How far it extends above the hands is not seen: no less than twice the height it was
      // taken at (held no higher than its middle), nor than object_min_aspect x its width (a
      // carton held low on its sides is taller than twice the grasp height), nor more than
      // object_max_height. Its centre stays that far above the hands' midpoint all along, and
      // never below it (taken from higher than it could stand: from no support we see).
      const double height =
          std::clamp(std::max(2.0 * (rest_z - support_z), c.object_min_aspect * width), 0.1, c.object_max_height_m);
      const double above_hands = std::max(0.0, support_z + 0.5 * height - rest_z);
      obj.size_m = Vector3d(c.object_depth_m, width, height);
      obj.pos_w.resize(nn);
      obj.quat_w.resize(nn);
      for (std::size_t f = 0; f < nn; ++f) {
        const auto k = static_cast<std::size_t>(std::clamp(static_cast<int>(f), gb, ge - 1));
        const Vector3d a = p[kLeftWrist][k], b = p[kRightWrist][k];
        const Vector3d y = (a - b).normalized();  // object y: right hand -> left hand
        Vector3d z = Vector3d::UnitZ() - Vector3d::UnitZ().dot(y) * y;
        z = z.norm() > 1e-6 ? z.normalized() : Vector3d::UnitX();
        Eigen::Matrix3d rot;
        rot.col(0) = y.cross(z);
        rot.col(1) = y;
        rot.col(2) = z;
        obj.pos_w[f] = 0.5 * (a + b) + above_hands * z;
        obj.quat_w[f] = Eigen::Quaterniond(rot).normalized();
      }
      // Held against the body: a box carried in both hands rests on the forearms and chest, its
      // rear face where the body is (the median over the grasp: leaning in to lift it brings the
      // chest closer for a moment). The hands stay on its side faces, at least 3 cm from its rear.
      {
        const Vector3d half = 0.5 * obj.size_m;
        const std::vector<int> geoms = body_geoms(m);
        sim::DataPtr d = sim::make_data(m);
        std::vector<double> needs;
        for (int f = gb; f < ge; ++f) {
          const auto ff = static_cast<std::size_t>(f);
          const Eigen::Matrix3d rt = obj.quat_w[ff].toRotationMatrix().transpose();
          double need = 0;
          for (const auto& [centre, radius] : body_spheres(m, d.get(), geoms, motion, f)) {
            const Vector3d q = rt * (centre - obj.pos_w[ff]);
            if (q.x() < 0 && std::abs(q.y()) < half.y() + radius && std::abs(q.z()) < half.z() + radius) {
              need = std::max(need, q.x() + radius + half.x());
            }
          }
          needs.push_back(need);
        }
        std::nth_element(needs.begin(), needs.begin() + static_cast<long>(needs.size() / 2), needs.end());
        const double forward = std::clamp(needs[needs.size() / 2], 0.0, std::max(0.0, half.x() - 0.03));
        for (std::size_t f = 0; f < nn; ++f) obj.pos_w[f] += forward * (obj.quat_w[f] * Vector3d::UnitX());
      }
      obj.plate_normal_obj = {Vector3d(0, -1, 0), Vector3d(0, 1, 0)};  // plates on the +y and -y faces
      r.object = obj;
    }
  }
  // hands: at rest in the world outside the grasp
  for (int l : {kLeftWrist, kRightWrist}) add_terrain_edges(l);

  // --- carving: links not touching a box must not be inside it ---------------------------------
  // A link inside a plateau outside the plateau's contact interval prunes the contacts whose own
  // square holds it (the paper's "would collide outside their interaction interval"); a point
  // inside the merged box but under no contact's square cuts the nearest box side past it.
  auto rebuild = [&](TerrainBox& box) {
    box.min = Vector2d::Constant(1e9);
    box.max = Vector2d::Constant(-1e9);
    std::vector<double> tops;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (e.pruned) continue;
      const double half = 0.5 * patch(e);
      box.min = box.min.cwiseMin(e.position_w.head<2>() - Vector2d::Constant(half));
      box.max = box.max.cwiseMax(e.position_w.head<2>() + Vector2d::Constant(half));
      tops.push_back(e.position_w.z());
    }
    if (tops.empty()) return;
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
  };
  // the hands at rest on a plateau's top touch it: the carving leaves them be
  std::vector<std::vector<int>> hands_on(r.terrain.size());
  for (int i = 0; i < static_cast<int>(r.edges.size()); ++i) {
    const Edge& e = r.edges[static_cast<std::size_t>(i)];
    if (e.scene != kTerrain || e.pruned || !is_hand(e.link)) continue;
    const int b = plateau_under_hand(e.position_w);
    if (b >= 0) hands_on[static_cast<std::size_t>(b)].push_back(i);
  }
  // Every live contact of `box` at least `inset` inside it.
  auto holds_all = [&](const TerrainBox& box, double inset) {
    if ((box.max - box.min).minCoeff() <= 0) return false;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (!e.pruned && !inside_xy(box, e.position_w.head<2>(), -inset)) return false;
    }
    return true;
  };
  // A split part holds a contact when the link's point stays 3 cm inside it all the while it
  // stands still there, and the part is no narrower than a hand's plateau.
  auto supports_all = [&](const TerrainBox& box) {
    if ((box.max - box.min).minCoeff() < c.hand_patch_m) return false;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (e.pruned) continue;
      for (int f = e.still_begin; f < e.still_end; ++f) {
        if (!inside_xy(box, p[static_cast<std::size_t>(e.link)][static_cast<std::size_t>(f)].head<2>(), -0.03))
          return false;
      }
    }
    return true;
  };
  auto median_top = [&](TerrainBox& box) {
    std::vector<double> tops;
    for (int ei : box.edges) {
      if (!r.edges[static_cast<std::size_t>(ei)].pruned)
        tops.push_back(r.edges[static_cast<std::size_t>(ei)].position_w.z());
    }
    if (tops.empty()) return;
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
  };
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    for (int pass = 0; pass < 64; ++pass) {
      bool changed = false;
      for (std::size_t f = 0; f < nn && !changed; ++f) {
        TerrainBox& box = r.terrain[b];  // (a split appends to r.terrain: re-fetched every frame)
        // probes: the sole centres (a toe over a box edge while stepping down is not a collision
        // the 5 cm grid could resolve), hands, seat point, knees and elbows
        std::vector<std::pair<int, Vector3d>> probes;  // (link or -1, point)
        probes.emplace_back(kLeftFoot, p[kLeftFoot][f]);
        probes.emplace_back(kRightFoot, p[kRightFoot][f]);
        probes.emplace_back(kLeftWrist, p[kLeftWrist][f]);
        probes.emplace_back(kRightWrist, p[kRightWrist][f]);
        probes.emplace_back(kPelvisLink, p[kPelvisLink][f]);
        for (const auto& q : t.extra[f]) probes.emplace_back(-1, q);
        for (const auto& [link, q] : probes) {
          if (!inside_xy(box, q.head<2>()) || q.z() > box.top_m - c.carve_margin_m) continue;
          // a link landing on or leaving its own contact (within approach_s of it) is touching
          bool touching = false, pruned_one = false;
          const int approach = static_cast<int>(c.approach_s * fps);
          auto touches = [&](int ei) {
            const Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || e.link != link) return;
            const int fi = static_cast<int>(f);
            if (fi >= e.begin && fi < e.end) touching = true;
            // landing or leaving: only a shallow dip below the top is the same contact
            if (fi >= e.begin - approach && fi < e.end + approach && box.top_m - q.z() < c.approach_depth_m)
              touching = true;
          };
          for (int ei : box.edges) touches(ei);
          // a hand pressing on the top: in its contact, or below the top all the way from it
          // (the frames the labels add to its contact below)
          for (int ei : hands_on[b]) {
            const Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || e.link != link) continue;
            const int fi = static_cast<int>(f);
            auto below_top = [&](int k) {
              const Vector3d& h = p[static_cast<std::size_t>(link)][static_cast<std::size_t>(k)];
              return inside_xy(box, h.head<2>()) && h.z() < box.top_m;
            };
            bool on = fi >= e.begin && fi < e.end;
            if (!on && fi >= e.end && fi < e.end + approach) {
              on = true;
              for (int k = e.end; k <= fi && on; ++k) on = below_top(k);
            }
            if (!on && fi < e.begin && fi >= e.begin - approach) {
              on = true;
              for (int k = fi; k < e.begin && on; ++k) on = below_top(k);
            }
            touching = touching || on;
          }
          if (touching) continue;
          // Cut the plateau before dropping a contact: first the box side that loses the least
          // area past the point, keeping every live contact 3 cm inside (then just inside) ...
          double best_area = -1;
          TerrainBox best = box;
          for (double inset : {0.03}) {
            for (int side = 0; side < 4; ++side) {
              TerrainBox trial = box;
              if (side == 0) trial.min.x() = q.x() + c.carve_margin_m;
              if (side == 1) trial.max.x() = q.x() - c.carve_margin_m;
              if (side == 2) trial.min.y() = q.y() + c.carve_margin_m;
              if (side == 3) trial.max.y() = q.y() - c.carve_margin_m;
              const double area = (trial.max - trial.min).cwiseMax(0.0).prod();
              if (holds_all(trial, inset) && area > best_area) {
                best_area = area;
                best = trial;
              }
            }
            if (best_area > 0) break;
          }
          if (best_area > 0) {
            box.min = best.min;
            box.max = best.max;
            changed = true;
            break;
          }
          // ... then a split: the contacts either side of a line through the point, each part cut
          // back to clear it (two plateaus of one box, the point between them)
          std::optional<std::pair<TerrainBox, TerrainBox>> split;
          double split_area = 0;
          for (int axis = 0; axis < 2 && !box.seat; ++axis) {  // (a seat is one sitting: not split)
            TerrainBox lo = box, hi = box;
            lo.edges.clear();
            hi.edges.clear();
            for (int ei : box.edges) {
              const Edge& e = r.edges[static_cast<std::size_t>(ei)];
              if (!e.pruned) (e.position_w[axis] < q[axis] ? lo : hi).edges.push_back(ei);
            }
            if (lo.edges.empty() || hi.edges.empty()) continue;
            lo.max[axis] = std::min(lo.max[axis], q[axis] - c.carve_margin_m);
            hi.min[axis] = std::max(hi.min[axis], q[axis] + c.carve_margin_m);
            if (!supports_all(lo) || !supports_all(hi)) continue;
            const double area = (lo.max - lo.min).prod() + (hi.max - hi.min).prod();
            if (area > split_area) {
              split_area = area;
              split.emplace(std::move(lo), std::move(hi));
            }
          }
          if (split) {
            auto& [lo, hi] = *split;
            median_top(lo);
            median_top(hi);
            box = lo;
            r.terrain.push_back(hi);
            hands_on.push_back(hands_on[b]);
            changed = true;
            break;
          }
          // no plateau holding them clears it: the contacts whose square holds the point collide
          // outside their interval and are dropped
          for (int ei : box.edges) {
            Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || (q.head<2>() - e.position_w.head<2>()).cwiseAbs().maxCoeff() > 0.5 * patch(e)) continue;
            e.pruned = true;
            e.prune_reason = std::string("its plateau would hold ") +
                             (link >= 0 ? link_name(link) : "a knee or elbow") + " inside the terrain at frame " +
                             std::to_string(f) + ", and no smaller or split plateau clears it";
            pruned_one = true;
          }
          if (!pruned_one) {
            // between the contacts' squares, yet no cut keeps them all: give up the nearest contact
            int nearest = -1;
            double best_d = 1e9;
            for (int ei : box.edges) {
              const Edge& e = r.edges[static_cast<std::size_t>(ei)];
              const double dist = (q.head<2>() - e.position_w.head<2>()).norm();
              if (!e.pruned && dist < best_d) {
                best_d = dist;
                nearest = ei;
              }
            }
            if (nearest >= 0) {
              Edge& e = r.edges[static_cast<std::size_t>(nearest)];
              e.pruned = true;
              e.prune_reason = std::string("its merged plateau would hold ") +
                               (link >= 0 ? link_name(link) : "a knee or elbow") + " inside the terrain at frame " +
                               std::to_string(f) + ", and no smaller or split plateau clears it";
              pruned_one = true;
            }
          }
          if (pruned_one) {
            rebuild(box);
            changed = true;
            break;
          }
        }
      }
      if (!changed) break;
    }
  }
  // boxes left without contacts go
  std::vector<TerrainBox> kept;
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    TerrainBox box = r.terrain[b];
    std::vector<int> live;
    for (int ei : box.edges) {
      if (!r.edges[static_cast<std::size_t>(ei)].pruned) live.push_back(ei);
    }
    for (int ei : box.edges)
      r.edges[static_cast<std::size_t>(ei)].support = live.empty() ? -1 : static_cast<int>(kept.size());
    if (live.empty() || (box.max - box.min).minCoeff() <= 0) continue;
    box.edges = live;
    kept.push_back(box);
  }
  r.terrain = std::move(kept);

  // hands on the plateaus
  for (Edge& e : r.edges) {
    if (e.scene != kTerrain || e.pruned || !is_hand(e.link)) continue;
    for (std::size_t b = 0; b < r.terrain.size(); ++b) {
      if (inside_xy(r.terrain[b], e.position_w.head<2>(), 0.05) &&
          std::abs(e.position_w.z() - r.terrain[b].top_m) < 0.05)
        e.support = static_cast<int>(b);
    }
    if (e.support < 0) {
      e.pruned = true;
      e.prune_reason = "no plateau under the hand";
    }
  }

  // a link landing on or leaving its plateau below the top (the approach dip the carving allowed)
  // is on it: those frames join its contact, so its label holds while it presses into the surface
  for (Edge& e : r.edges) {
    if (e.scene != kTerrain || e.pruned || e.support < 0) continue;
    const TerrainBox& box = r.terrain[static_cast<std::size_t>(e.support)];
    const auto below_top = [&](int f) {
      const Vector3d& q = t.point[static_cast<std::size_t>(f)][static_cast<std::size_t>(e.link)];
      return inside_xy(box, q.head<2>()) && q.z() < box.top_m;
    };
    while (e.begin > 0 && below_top(e.begin - 1)) --e.begin;
    while (e.end < static_cast<int>(nn) && below_top(e.end)) ++e.end;
  }

  // --- labels ----------------------------------------------------------------------------------
  r.labels.assign(nn, {});
  for (const Edge& e : r.edges) {
    if (e.pruned) continue;
    const std::size_t label = control::contact::label_index(static_cast<Link>(e.link), static_cast<Scene>(e.scene));
    for (int f = e.begin; f < e.end; ++f) r.labels[static_cast<std::size_t>(f)][label] = 1;
  }

  // --- elevation map (from the boxes) ------------------------------------------------------------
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
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

Feasibility check_feasibility(const mjModel* m, const motion::RobotMotion& motion, const Reconstruction& scene) {
  const Tracks t = track(m, motion);
  Feasibility out;
  auto terrain_height = [&](const Vector2d& xy) {
    double h = 0;
    for (const auto& box : scene.terrain) {
      if (inside_xy(box, xy)) h = std::max(h, box.top_m);
    }
    return h;
  };
  for (const Edge& e : scene.edges) {
    if (e.pruned || e.scene != kTerrain || (e.link != kLeftFoot && e.link != kRightFoot)) continue;
    for (int f = e.still_begin; f < e.still_end; ++f) {  // standing flat
      const Vector3d& q = t.point[static_cast<std::size_t>(f)][static_cast<std::size_t>(e.link)];
      out.max_support_residual_m = std::max(out.max_support_residual_m, std::abs(q.z() - terrain_height(q.head<2>())));
      ++out.checked_contacts;
    }
  }
  for (std::size_t f = 0; f < t.point.size(); ++f) {
    auto probe = [&](int link, const Vector3d& q) {
      if (link >= 0 && scene.labels[f][control::contact::label_index(static_cast<Link>(link), kTerrain)]) return;
      for (const auto& box : scene.terrain) {
        if (inside_xy(box, q.head<2>()) && box.top_m - q.z() > out.max_penetration_m) {
          out.max_penetration_m = box.top_m - q.z();
          out.worst_frame = static_cast<int>(f);
          out.worst_link = link >= 0 ? link_name(link) : "knee or elbow";
        }
      }
    };
    for (int l = 0; l < kNumLinks; ++l) probe(l, t.point[f][static_cast<std::size_t>(l)]);
    for (const auto& q : t.extra[f]) probe(-1, q);
  }
  return out;
}

}  // namespace scenebot::scene
