// The reconstruction's first stage: the key links' tracks (tracks.hpp).
#include "tracks.hpp"

#include <cmath>

#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace scenebot::scene {

using Eigen::Vector3d;

Tracks track(const mjModel* m, const motion::RobotMotion& motion) {
  const int site[kNumLinks - 1] = {
      sim::require_id(m, mjOBJ_SITE, "left_hand_site"), sim::require_id(m, mjOBJ_SITE, "right_hand_site"),
      sim::require_id(m, mjOBJ_SITE, "left_foot_site"), sim::require_id(m, mjOBJ_SITE, "right_foot_site")};
  const int pelvis = sim::require_id(m, mjOBJ_BODY, "pelvis");
  const int extra[4] = {
      sim::require_id(m, mjOBJ_BODY, "left_knee_link"), sim::require_id(m, mjOBJ_BODY, "right_knee_link"),
      sim::require_id(m, mjOBJ_BODY, "left_elbow_link"), sim::require_id(m, mjOBJ_BODY, "right_elbow_link")};
  const int ankle[2] = {sim::require_id(m, mjOBJ_BODY, "left_ankle_pitch_link"),
                        sim::require_id(m, mjOBJ_BODY, "right_ankle_pitch_link")};
  const int sole[2] = {sim::require_id(m, mjOBJ_GEOM, "left_foot_collision"),
                       sim::require_id(m, mjOBJ_GEOM, "right_foot_collision")};
  sim::DataPtr d = sim::make_data(m);
  Tracks t;
  const auto n = static_cast<std::size_t>(motion.num_frames());
  t.point.resize(n);
  t.extra.resize(n);
  t.sole_corners.resize(n);
  t.foot_lowest.resize(n);
  t.com.resize(n);
  t.pelvis_yaw.resize(n);
  auto rot_of = [](const double* xmat) {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(xmat).eval();
  };
  for (std::size_t f = 0; f < n; ++f) {
    sim::set_qpos(m, d.get(), motion, static_cast<int>(f));
    mj_kinematics(m, d.get());
    mj_comPos(m, d.get());
    t.com[f] = Vector3d(d->subtree_com + 3 * pelvis);  // the robot's, without an object in the scene
    const double* q = d->xquat + 4 * pelvis;
    t.pelvis_yaw[f] = std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
    for (int l = 0; l < 4; ++l) t.point[f][static_cast<std::size_t>(l)] = Vector3d(d->site_xpos + 3 * site[l]);
    // seat point: 10 cm straight below the pelvis origin (the buttocks of a seated G1; a pelvis
    // lying on its back rests that low too, not along its own down axis)
    t.point[f][kPelvisLink] = Vector3d(d->xpos + 3 * pelvis) - Vector3d(0, 0, 0.10);
    for (int e = 0; e < 4; ++e) t.extra[f][static_cast<std::size_t>(e)] = Vector3d(d->xpos + 3 * extra[e]);
    for (int s = 0; s < 2; ++s) {  // the shin between knee and ankle
      t.extra[f][static_cast<std::size_t>(4 + s)] =
          0.5 * (Vector3d(d->xpos + 3 * extra[s]) + Vector3d(d->xpos + 3 * ankle[s]));
    }
    for (int s = 0; s < 2; ++s) {
      const Vector3d c(d->geom_xpos + 3 * sole[s]);
      const Eigen::Matrix3d r = rot_of(d->geom_xmat + 9 * sole[s]);
      const double* h = m->geom_size + 3 * sole[s];
      int k = 0;
      double lowest = 1e9;
      for (double sx : {-1.0, 1.0}) {
        for (double sy : {-1.0, 1.0}) {
          t.sole_corners[f][static_cast<std::size_t>(s)][static_cast<std::size_t>(k++)] =
              c + r * Vector3d(sx * h[0], sy * h[1], -h[2]);
          for (double sz : {-1.0, 1.0})
            lowest = std::min(lowest, (c + r * Vector3d(sx * h[0], sy * h[1], sz * h[2])).z());
        }
      }
      t.foot_lowest[f][static_cast<std::size_t>(s)] = lowest;
    }
  }
  return t;
}

}  // namespace scenebot::scene
