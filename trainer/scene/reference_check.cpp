// Can a body follow this reference? (reference_check.hpp)
#include "scenebot/scene/reference_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "polygon.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/object_assist.hpp"
#include "tracks.hpp"

namespace scenebot::scene {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
namespace contact = control::contact;

constexpr double kGravity = 9.81;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Distance from `p` to an axis-aligned solid [lo, hi] (0 inside).
double box_distance(const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
  return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
}

/// Height of the surface under `xy`: the highest box whose footprint holds it, else the floor.
double surface_under(const Vector2d& xy, const std::vector<TerrainBox>& terrain) {
  double z = 0;
  for (const TerrainBox& b : terrain) {
    if ((xy.array() >= b.min.array()).all() && (xy.array() <= b.max.array()).all()) z = std::max(z, b.top_m);
  }
  return z;
}

double terrain_distance(const Vector3d& p, const std::vector<TerrainBox>& terrain) {
  double d = std::max(0.0, p.z());  // the floor
  for (const TerrainBox& b : terrain) {
    d = std::min(d, box_distance(p, Vector3d(b.min.x(), b.min.y(), 0), Vector3d(b.max.x(), b.max.y(), b.top_m)));
  }
  return d;
}

double object_distance(const Vector3d& p, const ObjectModel& o, std::size_t f) {
  if (o.pos_w.empty()) return kNaN;
  const std::size_t k = std::min(f, o.pos_w.size() - 1);
  const Vector3d local = o.quat_w[k].conjugate() * (p - o.pos_w[k]);
  return box_distance(local, -0.5 * o.size_m, 0.5 * o.size_m);
}

std::string at_times(int begin, int end, double fps) {
  char s[64];
  std::snprintf(s, sizeof s, "%.2f-%.2f s", begin / fps, end / fps);
  return s;
}

/// Runs of frames where `bad(f)` holds, longer than `min_frames`.
template <class Bad>
std::vector<std::pair<int, int>> runs(int n, int min_frames, Bad bad) {
  std::vector<std::pair<int, int>> out;
  for (int f = 0; f < n;) {
    if (!bad(f)) {
      ++f;
      continue;
    }
    int e = f;
    while (e < n && bad(e)) ++e;
    if (e - f > min_frames) out.emplace_back(f, e);
    f = e;
  }
  return out;
}

}  // namespace

SceneGeometry scene_geometry(const Reconstruction& r) { return {r.terrain, r.object}; }

SceneGeometry read_scene_geometry(const std::string& scene_xml) {
  const sim::ModelPtr m = sim::load_model(scene_xml);
  SceneGeometry g;
  for (int i = 0; i < m->ngeom; ++i) {
    if (m->geom_bodyid[i] != 0 || m->geom_type[i] != mjGEOM_BOX) continue;
    const double* q = m->geom_quat + 4 * i;
    if (std::abs(std::abs(q[0]) - 1) > 1e-6) {
      throw std::runtime_error(scene_xml + ": terrain geom " + std::to_string(i) +
                               " is turned; the check takes axis-aligned boxes");
    }
    const double* c = m->geom_pos + 3 * i;
    const double* h = m->geom_size + 3 * i;
    TerrainBox b;
    b.min = Vector2d(c[0] - h[0], c[1] - h[1]);
    b.max = Vector2d(c[0] + h[0], c[1] + h[1]);
    b.top_m = c[2] + h[2];
    g.terrain.push_back(b);
  }
  const int object = mj_name2id(m.get(), mjOBJ_BODY, "object");
  if (object >= 0) {
    ObjectModel o;
    for (int i = 0; i < m->ngeom; ++i) {
      if (m->geom_bodyid[i] == object && m->geom_type[i] == mjGEOM_BOX) o.size_m = 2 * Vector3d(m->geom_size + 3 * i);
    }
    const std::filesystem::path csv = std::filesystem::path(scene_xml).parent_path() / "object_trajectory.csv";
    if (std::filesystem::exists(csv)) {
      const sim::ObjectTrajectory t = sim::ObjectTrajectory::read_csv(csv.string());
      o.pos_w = t.pos_w;
      o.quat_w = t.quat_w;
    }
    g.object = o;
  }
  return g;
}

ReferenceCheck check_reference(const mjModel* g1, const motion::RobotMotion& motion,
                               const std::vector<contact::Labels>& labels, const SceneGeometry& scene,
                               const CheckConfig& c) {
  const int n = motion.num_frames();
  if (!labels.empty() && static_cast<int>(labels.size()) != n) {
    throw std::invalid_argument("check_reference: " + std::to_string(labels.size()) + " label rows for " +
                                std::to_string(n) + " motion frames");
  }
  const Tracks t = track(g1, motion);
  ReferenceCheck out;
  out.fps = motion.fps;
  out.frames.resize(static_cast<std::size_t>(n));
  const double dt = 1.0 / motion.fps;
  const int k = std::max(1, static_cast<int>(std::lround(c.accel_span_s * motion.fps)));
  const auto on = [&](std::size_t f, contact::Link l, contact::Scene s) {
    return !labels.empty() && labels[f][contact::label_index(l, s)] != 0;
  };
  for (int fi = 0; fi < n; ++fi) {
    const auto f = static_cast<std::size_t>(fi);
    FrameCheck& fc = out.frames[f];
    std::vector<Vector2d> polygon;
    double support_z = 0;
    int support_points = 0;
    const auto add = [&](const Vector3d& p) {
      polygon.push_back(p.head<2>());
      support_z += p.z();
      ++support_points;
    };
    for (int s = 0; s < 2; ++s) {
      const contact::Link foot = contact::kFeet[static_cast<std::size_t>(s)];
      const Vector3d& sole = t.point[f][foot];
      const std::size_t a = static_cast<std::size_t>(std::max(0, fi - 1)),
                        b = static_cast<std::size_t>(std::min(n - 1, fi + 1));
      const double speed =
          b > a ? (t.point[b][foot] - t.point[a][foot]).norm() / (static_cast<double>(b - a) * dt) : 0.0;
      const bool resting =
          t.foot_lowest[f][static_cast<std::size_t>(s)] - surface_under(sole.head<2>(), scene.terrain) <
              c.support_height_m &&
          speed < c.support_speed_m_s;
      if (!resting && !on(f, foot, contact::kTerrain)) continue;
      fc.supports |= static_cast<std::uint8_t>(1u << foot);
      for (const Vector3d& corner : t.sole_corners[f][static_cast<std::size_t>(s)]) add(corner);
    }
    for (std::size_t knee = 0; knee < 2; ++knee) {  // kneeling (tracks.hpp: extra 0, 1)
      const Vector3d& p = t.extra[f][knee];
      if (p.z() - surface_under(p.head<2>(), scene.terrain) < c.knee_support_height_m) add(p);
    }
    if (on(f, contact::kPelvis, contact::kTerrain)) {
      fc.supports |= static_cast<std::uint8_t>(1u << contact::kPelvis);
      const Vector3d& seat = t.point[f][contact::kPelvis];
      const double yaw = t.pelvis_yaw[f];
      const Vector3d fwd(std::cos(yaw), std::sin(yaw), 0), left(-std::sin(yaw), std::cos(yaw), 0);
      for (double x : {-c.seat_back_m, c.seat_front_m}) {
        for (double y : {-c.seat_half_width_m, c.seat_half_width_m}) add(seat + x * fwd + y * left);
      }
    }
    for (const contact::Link hand : contact::kHands) {
      if (!on(f, hand, contact::kTerrain)) continue;
      fc.supports |= static_cast<std::uint8_t>(1u << hand);
      add(t.point[f][hand]);
    }
    // labels out of reach of the surfaces they name
    for (std::size_t i = 0; i < contact::kNumLabels && !labels.empty(); ++i) {
      if (labels[f][i] == 0) continue;
      const Vector3d& p = t.point[f][contact::link_of(i)];
      const double d = contact::scene_of(i) == contact::kTerrain ? terrain_distance(p, scene.terrain)
                       : scene.object                            ? object_distance(p, *scene.object, f)
                                                                 : kNaN;
      if (!(d <= c.reach_m)) fc.unreachable |= static_cast<std::uint16_t>(1u << i);
    }
    if (polygon.empty()) {
      fc.zmp_outside_m = fc.com_outside_m = kNaN;
      continue;
    }
    support_z /= support_points;
    const std::vector<Vector2d> hull = convex_hull(polygon);
    const Vector3d& com = t.com[f];
    // central differences about the nearest frame with k frames on either side
    const auto mid = static_cast<std::size_t>(std::clamp(fi, std::min(k, n - 1), std::max(n - 1 - k, 0)));
    const auto lo = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(mid) - k));
    const auto hi = std::min(static_cast<std::size_t>(n - 1), mid + static_cast<std::size_t>(k));
    const Vector3d accel = hi - mid == mid - lo && hi > mid
                               ? Vector3d((t.com[hi] - 2 * t.com[mid] + t.com[lo]) /
                                          (static_cast<double>((hi - mid) * (hi - mid)) * dt * dt))
                               : Vector3d::Zero();
    fc.com_outside_m = signed_distance(com.head<2>(), hull);
    if (kGravity + accel.z() < 0.25 * kGravity) {  // falling near freely: the supports carry (almost) nothing
      fc.zmp_outside_m = kNaN;
      continue;
    }
    const double lever = (com.z() - support_z) / (kGravity + accel.z());
    fc.zmp_outside_m = signed_distance(com.head<2>() - lever * accel.head<2>(), hull);
  }
  // stretches no controller can follow
  const auto frames_of = [&](double s) { return static_cast<int>(std::lround(s * motion.fps)); };
  const auto outside = [&](int f) { return out.frames[static_cast<std::size_t>(f)].zmp_outside_m > c.margin_m; };
  const auto flight = [&](int f) { return std::isnan(out.frames[static_cast<std::size_t>(f)].zmp_outside_m); };
  for (int f = 0; f < n; ++f) {
    const FrameCheck& fc = out.frames[static_cast<std::size_t>(f)];
    out.frames_outside += outside(f);
    out.frames_flight += flight(f);
    out.frames_unreachable += fc.unreachable != 0;
    if (fc.zmp_outside_m > out.worst_outside_m || (out.worst_frame < 0 && !flight(f)))
      out.worst_outside_m = fc.zmp_outside_m, out.worst_frame = f;
  }
  char why[160];
  for (const auto& [b, e] : runs(n, frames_of(c.max_outside_s), outside)) {
    double worst = 0, com = -1e9;
    for (int f = b; f < e; ++f) {
      worst = std::max(worst, out.frames[static_cast<std::size_t>(f)].zmp_outside_m);
      com = std::max(com, out.frames[static_cast<std::size_t>(f)].com_outside_m);
    }
    std::snprintf(why, sizeof why,
                  "balance: %s with the zero-moment point up to %.3f m outside the support (centre of mass %.3f m)",
                  at_times(b, e, motion.fps).c_str(), worst, com);
    out.infeasible.push_back({b, e, why});
  }
  for (const auto& [b, e] : runs(n, frames_of(c.max_flight_s), flight)) {
    std::snprintf(why, sizeof why, "flight: %s with nothing holding the body up", at_times(b, e, motion.fps).c_str());
    out.infeasible.push_back({b, e, why});
  }
  for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
    const auto unreachable = [&](int f) { return (out.frames[static_cast<std::size_t>(f)].unreachable >> i) & 1u; };
    for (const auto& [b, e] : runs(n, frames_of(c.max_outside_s), unreachable)) {
      std::snprintf(why, sizeof why, "label: %s x %s at %s out of reach (over %.2f m from it)",
                    contact::link_name(contact::link_of(i)).data(), contact::scene_name(contact::scene_of(i)).data(),
                    at_times(b, e, motion.fps).c_str(), c.reach_m);
      out.infeasible.push_back({b, e, why});
    }
  }
  std::sort(out.infeasible.begin(), out.infeasible.end(),
            [](const Span& a, const Span& b) { return a.begin < b.begin; });
  return out;
}

void check_collisions(const mjModel* m, const motion::RobotMotion& motion, const std::vector<contact::Labels>& labels,
                      ReferenceCheck& check, const CheckConfig& c) {
  const int n = motion.num_frames();
  if (static_cast<int>(check.frames.size()) != n || (!labels.empty() && static_cast<int>(labels.size()) != n))
    throw std::invalid_argument("check_collisions: the check, the labels and the motion differ in frames");
  // the label links' bodies, in contact::Link order, and which robot body is one of them
  constexpr std::string_view kLinkBodies[contact::kNumLinks] = {
      robot::g1::kLeftWrist, robot::g1::kRightWrist, robot::g1::kLeftFoot, robot::g1::kRightFoot, robot::g1::kPelvis};
  std::vector<int> link_of_body(static_cast<std::size_t>(m->nbody), -1);
  for (int l = 0; l < contact::kNumLinks; ++l) {
    const int b = mj_name2id(m, mjOBJ_BODY, std::string(kLinkBodies[l]).c_str());
    if (b < 0) throw std::invalid_argument("check_collisions: the scene has no body " + std::string(kLinkBodies[l]));
    link_of_body[static_cast<std::size_t>(b)] = l;
  }
  const int robot_root = m->body_rootid[mj_name2id(m, mjOBJ_BODY, std::string(robot::g1::kPelvis).c_str())];
  const sim::DataPtr d = sim::make_data(m, nullptr);
  for (int f = 0; f < n; ++f) {
    sim::set_qpos(m, d.get(), motion, f);
    mj_kinematics(m, d.get());
    mj_collision(m, d.get());
    FrameCheck& fc = check.frames[static_cast<std::size_t>(f)];
    double most = 0;  // the farthest any contact is beyond what it may
    for (int k = 0; k < d->ncon; ++k) {
      const mjContact& con = d->contact[k];
      const int b1 = m->geom_bodyid[con.geom1], b2 = m->geom_bodyid[con.geom2];
      if ((b1 == 0) == (b2 == 0)) continue;  // robot (or object) against the world's geoms only
      const int body = b1 == 0 ? b2 : b1;
      if (m->body_rootid[body] != robot_root) continue;  // not the object
      const int link = link_of_body[static_cast<std::size_t>(body)];
      const bool labelled = link >= 0 && !labels.empty() &&
                            labels[static_cast<std::size_t>(f)]
                                  [contact::label_index(static_cast<contact::Link>(link), contact::kTerrain)];
      const double beyond = -con.dist - (labelled ? c.contact_sink_m : c.collision_depth_m);
      if (beyond > most) {
        most = beyond;
        fc.penetration_m = static_cast<float>(-con.dist);
        fc.colliding_body = static_cast<std::int16_t>(body);
      }
    }
    check.frames_colliding += fc.colliding_body >= 0;
  }
  const int min_frames = static_cast<int>(std::lround(c.max_collision_s * motion.fps));
  const auto colliding = [&](int f) { return check.frames[static_cast<std::size_t>(f)].colliding_body >= 0; };
  char why[200];
  for (const auto& [b, e] : runs(n, min_frames, colliding)) {
    int worst = b;
    for (int f = b; f < e; ++f) {
      if (check.frames[static_cast<std::size_t>(f)].penetration_m >
          check.frames[static_cast<std::size_t>(worst)].penetration_m)
        worst = f;
    }
    const FrameCheck& w = check.frames[static_cast<std::size_t>(worst)];
    std::snprintf(why, sizeof why, "collision: %s with %s up to %.1f cm into the terrain (at %.2f s)",
                  at_times(b, e, motion.fps).c_str(), mj_id2name(m, mjOBJ_BODY, w.colliding_body),
                  100 * w.penetration_m, worst / motion.fps);
    check.infeasible.push_back({b, e, why});
  }
  std::sort(check.infeasible.begin(), check.infeasible.end(),
            [](const Span& a, const Span& b) { return a.begin < b.begin; });
}

std::string ReferenceCheck::summary() const {
  const int n = static_cast<int>(frames.size());
  char head[256];
  std::snprintf(head, sizeof head,
                "%d frames: %d with the zero-moment point outside the support (worst %.3f m at %.2f s), %d in flight, "
                "%d with a label out of reach, %d through the terrain",
                n, frames_outside, worst_outside_m, worst_frame / fps, frames_flight, frames_unreachable,
                frames_colliding);
  std::string s = std::string(feasible() ? "feasible: " : "INFEASIBLE: ") + head;
  for (const Span& span : infeasible) s += "; " + span.why;
  return s;
}

void write_check_plot(const ReferenceCheck& check, const std::string& title, const std::string& png_path) {
  std::vector<double> x, zmp, com, into, bad;
  for (std::size_t f = 0; f < check.frames.size(); ++f) {
    x.push_back(static_cast<double>(f) / check.fps);
    zmp.push_back(check.frames[f].zmp_outside_m);
    com.push_back(check.frames[f].com_outside_m);
    into.push_back(check.frames[f].colliding_body >= 0 ? check.frames[f].penetration_m : kNaN);
    bad.push_back(kNaN);
  }
  for (const Span& s : check.infeasible) {
    for (int f = s.begin; f < s.end; ++f) bad[static_cast<std::size_t>(f)] = 0.0;
  }
  core::write_png(
      core::plot_curves(x,
                        {{"zero-moment point outside the support (m)", zmp},
                         {"centre of mass outside the support (m)", com},
                         {"reference pose in the terrain (m)", into},
                         {"infeasible", bad}},
                        title + (check.feasible() ? ": feasible" : ": INFEASIBLE"), "time (s)", "m (< 0: inside)"),
      png_path);
}

}  // namespace scenebot::scene
