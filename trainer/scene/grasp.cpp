// The reconstruction's carried object: both hands hold their distance while the pair travels, close in on it, and press
// on no terrain (stages.hpp).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>

#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "stages.hpp"

namespace scenebot::scene::stages {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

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

}  // namespace

void find_object(Context& x) {
  const mjModel* m = x.m;
  const motion::RobotMotion& motion = x.motion;
  const SceneConfig& c = x.c;
  const int n = x.n;
  const std::size_t nn = x.nn;
  const double fps = x.fps;
  const int min_frames = x.min_frames;
  const auto& p = x.p;
  const auto& speed = x.speed;
  const auto& sole_z = x.sole_z;
  const double palm = x.palm;
  Reconstruction& r = x.r;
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
        if (speed[hh][ff] < c.release_speed_m_s && x.plateau_under_hand(p[hh][ff]) >= 0) {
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
      obj.grip_m = c.object_grip_m;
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
}

}  // namespace scenebot::scene::stages
