// Hindsight scene reconstruction: interaction graph, terrain, object, labels (see scene.hpp); the
// stages are in their own files (stages.hpp lists them).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "polygon.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "stages.hpp"
#include "tracks.hpp"

namespace scenebot::scene {

using Eigen::Vector2d;
using Eigen::Vector3d;
using stages::inside_xy;

namespace stages {
namespace {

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

}  // namespace

Context::Context(const mjModel* model, const motion::RobotMotion& mo, const SceneConfig& config)
    : m(model),
      motion(mo),
      c(config),
      n(mo.num_frames()),
      nn(static_cast<std::size_t>(n)),
      fps(mo.fps),
      min_frames(std::max(2, static_cast<int>(std::lround(c.min_contact_s * fps)))),
      t(track(model, mo)),
      palm(m->geom_size[3 * sim::require_id(m, mjOBJ_GEOM, "left_hand_collision")]) {
  r.fps = fps;
  r.frames = n;
  r.link_points = t.point;
  for (int l = 0; l < kNumLinks; ++l) {
    const auto ll = static_cast<std::size_t>(l);
    p[ll].resize(nn);
    for (std::size_t f = 0; f < nn; ++f) p[ll][f] = t.point[f][ll];
    derivatives(p[ll], fps, speed[ll], accel[ll]);
  }
  sole_z.resize(nn);
  for (std::size_t f = 0; f < nn; ++f) sole_z[f] = std::min(p[kLeftFoot][f].z(), p[kRightFoot][f].z());
  com_off_soles.resize(nn);
  for (std::size_t f = 0; f < nn; ++f) {
    std::vector<Vector2d> soles;
    for (const auto& foot_corners : t.sole_corners[f]) {
      for (const Vector3d& q : foot_corners) soles.push_back(q.head<2>());
    }
    com_off_soles[f] = signed_distance(t.com[f].head<2>(), convex_hull(soles));
  }
}

bool Context::in_grasp(int link, int f) const {
  return r.object.has_value() && is_hand(link) && f >= r.object->grasp_begin && f < r.object->grasp_end;
}

int Context::plateau_under_hand(const Vector3d& q) const {
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    const TerrainBox& box = r.terrain[b];
    if (inside_xy(box, q.head<2>(), 0.05) && q.z() > box.top_m - c.approach_depth_m &&
        q.z() < box.top_m + palm + c.ground_height_m) {
      return static_cast<int>(b);
    }
  }
  return -1;
}

double Context::patch(const Edge& e) const {
  return e.link == kPelvisLink ? c.seat_patch_m
                               : (e.link == kLeftFoot || e.link == kRightFoot ? c.foot_patch_m : c.hand_patch_m);
}

}  // namespace stages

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
      {c.limb_radius_m, "limb_radius_m"},
      {c.approach_s, "approach_s"},
      {c.approach_depth_m, "approach_depth_m"},
      {c.hand_support_body_travel_m, "hand_support_body_travel_m"},
      {c.grasp_min_travel_m, "grasp_min_travel_m"},
      {c.grasp_min_lift_m, "grasp_min_lift_m"},
      {c.object_min_aspect, "object_min_aspect"},
      {c.object_grip_m, "object_grip_m"},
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
  stages::Context x(m, motion, c);
  // feet and seats first: their plateaus decide whether hands press on terrain or hold an object
  for (int l : {kLeftFoot, kRightFoot, kPelvisLink}) stages::add_terrain_edges(x, l);
  stages::build_plateaus(x);
  stages::find_object(x);
  // hands: at rest in the world outside the grasp
  for (int l : {kLeftWrist, kRightWrist}) stages::add_terrain_edges(x, l);
  stages::carve(x);
  stages::write_labels(x);
  stages::build_elevation(x);
  x.r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return std::move(x.r);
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
