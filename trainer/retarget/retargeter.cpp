#include "scenebot/retarget/retargeter.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "scenebot/motion/resample.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace scenebot::retarget {
namespace {

namespace g1 = robot::g1;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using RowJac = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kNq = 7 + static_cast<int>(g1::kNumJoints);
constexpr int kNv = 6 + static_cast<int>(g1::kNumJoints);

// Orientation targets built from bone directions.
enum class FrameKind { kNone, kPelvis, kChest, kLeftFoot, kRightFoot };

// One robot body pulled towards a keypoint (position) and/or a bone-direction frame (rotation).
// Stage 1 (orientation) then stage 2 (position), as GMR; weights are 1/m and 1/rad.
// `base` >= 0 makes the position target relative: the robot's base point plus the human's bone
// vector (base keypoint -> keypoint) scaled to the robot's limb, so arms keep their own lengths
// even though the G1's torso is proportionally longer than a human's.
struct BodyTarget {
  const char* body;
  int keypoint;  // -1: no position target
  FrameKind frame;
  double pos_w1, rot_w1, pos_w2, rot_w2;
  int base;  // index into kTargets, or -1
};

constexpr BodyTarget kTargets[] = {
    {"pelvis", kPelvis, FrameKind::kPelvis, 10, 10, 3, 5, -1},
    {"left_hip_roll_link", kLeftHip, FrameKind::kNone, 0, 0, 1, 0, -1},
    {"left_knee_link", kLeftKnee, FrameKind::kNone, 0, 0, 4, 0, -1},
    {"left_ankle_roll_link", kLeftAnkle, FrameKind::kLeftFoot, 3, 5, 10, 3, -1},
    {"right_hip_roll_link", kRightHip, FrameKind::kNone, 0, 0, 1, 0, -1},
    {"right_knee_link", kRightKnee, FrameKind::kNone, 0, 0, 4, 0, -1},
    {"right_ankle_roll_link", kRightAnkle, FrameKind::kRightFoot, 3, 5, 10, 3, -1},
    {"torso_link", -1, FrameKind::kChest, 0, 8, 0, 5, -1},
    {"left_shoulder_roll_link", kLeftShoulder, FrameKind::kNone, 0, 0, 1, 0, -1},
    {"left_elbow_link", kLeftElbow, FrameKind::kNone, 0, 0, 4, 0, 8},
    {"left_wrist_roll_link", kLeftWrist, FrameKind::kNone, 0, 0, 5, 0, 9},
    {"right_shoulder_roll_link", kRightShoulder, FrameKind::kNone, 0, 0, 1, 0, -1},
    {"right_elbow_link", kRightElbow, FrameKind::kNone, 0, 0, 4, 0, 11},
    {"right_wrist_roll_link", kRightWrist, FrameKind::kNone, 0, 0, 5, 0, 12},
};
constexpr int kNumTargets = static_cast<int>(std::size(kTargets));

// A right-handed frame with y along `left` and z as close to `up` as possible (x = forward).
Quaterniond frame_from(const Vector3d& left, const Vector3d& up) {
  const Vector3d y = left.normalized();
  Vector3d z = up - up.dot(y) * y;
  if (z.norm() < 1e-9) z = Vector3d::UnitZ() - y.z() * y;
  z.normalize();
  Eigen::Matrix3d r;
  r.col(0) = y.cross(z);
  r.col(1) = y;
  r.col(2) = z;
  return Quaterniond(r).normalized();
}

// Rotation vector (world frame) taking `from` to `to`.
Vector3d rotation_error(const Quaterniond& to, const Quaterniond& from) {
  Quaterniond d = to * from.conjugate();
  if (d.w() < 0) d.coeffs() = -d.coeffs();
  const double s = d.vec().norm();
  if (s < 1e-12) return 2.0 * d.vec();
  return d.vec() * (2.0 * std::atan2(s, d.w()) / s);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Foot plants: the ankle is slow (speed hysteresis) and at its local support height (the lowest
// it gets within +-0.5 s, so box tops count as support and a heel-off does not); plants shorter
// than `min_frames` are dropped.
std::vector<bool> detect_stance(const std::vector<Vector3d>& ankle, double fps, const RetargetOptions& o) {
  const int n = static_cast<int>(ankle.size());
  const int window = std::max(1, static_cast<int>(0.5 * fps));
  std::vector<bool> stance(static_cast<std::size_t>(n), false);
  bool planted = false;
  for (int f = 0; f < n; ++f) {
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    const double speed =
        b > a ? (ankle[static_cast<std::size_t>(b)] - ankle[static_cast<std::size_t>(a)]).norm() * fps / (b - a) : 0.0;
    double support = ankle[static_cast<std::size_t>(f)].z();
    for (int k = std::max(0, f - window); k <= std::min(n - 1, f + window); ++k)
      support = std::min(support, ankle[static_cast<std::size_t>(k)].z());
    const bool low = ankle[static_cast<std::size_t>(f)].z() - support < o.stance_height_m;
    planted = low && (planted ? speed < o.stance_exit_speed_m_s : speed < o.stance_enter_speed_m_s);
    stance[static_cast<std::size_t>(f)] = planted;
  }
  for (int f = 0; f < n;) {
    if (!stance[static_cast<std::size_t>(f)]) {
      ++f;
      continue;
    }
    int e = f;
    while (e < n && stance[static_cast<std::size_t>(e)]) ++e;
    if (e - f < o.stance_min_frames) std::fill(stance.begin() + f, stance.begin() + e, false);
    f = e;
  }
  return stance;
}

// Lowest point of a box geom (world z), from its current pose.
double box_bottom(const mjModel* m, const mjData* d, int geom) {
  const double* r = d->geom_xmat + 9 * geom;  // row-major: world = R * local
  const double* h = m->geom_size + 3 * geom;
  return d->geom_xpos[3 * geom + 2] - (std::fabs(r[6]) * h[0] + std::fabs(r[7]) * h[1] + std::fabs(r[8]) * h[2]);
}

struct FootGeoms {
  int geom[2];
  int site[2];
};

FootGeoms foot_geoms(const mjModel* m) {
  FootGeoms f{};
  f.geom[0] = sim::require_id(m, mjOBJ_GEOM, "left_foot_collision");
  f.geom[1] = sim::require_id(m, mjOBJ_GEOM, "right_foot_collision");
  f.site[0] = sim::require_id(m, mjOBJ_SITE, "left_foot_site");
  f.site[1] = sim::require_id(m, mjOBJ_SITE, "right_foot_site");
  for (int g : f.geom) {
    if (m->geom_type[g] != mjGEOM_BOX) throw std::invalid_argument("G1 model: foot collision geoms must be boxes");
  }
  return f;
}

void write_frame(const mjModel* m, const double* qpos, motion::RobotMotion& out, std::size_t f) {
  out.root_pos_w[f] = Vector3d(qpos[0], qpos[1], qpos[2]);
  out.root_quat_w[f] = Quaterniond(qpos[3], qpos[4], qpos[5], qpos[6]).normalized();
  for (std::size_t j = 0; j < g1::kNumJoints; ++j)
    out.joint_pos[f][static_cast<Eigen::Index>(j)] = qpos[m->jnt_qposadr[j + 1]];
}

}  // namespace

struct Retargeter::Impl {
  const mjModel* m;
  RetargetOptions o;
  sim::DataPtr d;
  int body_id[kNumTargets];
  int joint_qpos[g1::kNumJoints];
  int joint_dof[g1::kNumJoints];
  double lower[g1::kNumJoints], upper[g1::kNumJoints], q_default[g1::kNumJoints];
  FootGeoms feet;
  double robot_leg_m = 0;           // hip roll -> knee -> ankle roll, default pose
  double robot_arm_m = 0;           // shoulder roll -> elbow -> wrist roll (the wrist joint), default pose
  double robot_ankle_height_m = 0;  // ankle-roll origin above the ground, default pose
  RowJac jp[kNumTargets], jr[kNumTargets], jac;
  Vector3d point[kNumTargets];
  double limb_scale = 1.0;  // robot arm / (scaled) human arm, per clip
  int default_key = 0;
  double last_error[kNumTargets] = {};
  Vector3d point_offset[kNumTargets];  // body frame

  Impl(const mjModel* model, RetargetOptions options) : m(model), o(options), feet(foot_geoms(model)) {
    if (m->nq != kNq || m->nv != kNv || m->jnt_type[0] != mjJNT_FREE) {
      throw std::invalid_argument("retarget: the model is not the G1 (free joint + 29 hinges)");
    }
    d = sim::make_data(m);
    default_key = sim::require_id(m, mjOBJ_KEY, "default");
    for (int t = 0; t < kNumTargets; ++t) body_id[t] = sim::require_id(m, mjOBJ_BODY, kTargets[t].body);
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const int jid = sim::require_id(m, mjOBJ_JOINT, std::string(g1::kJoints[j].name) + "_joint");
      joint_qpos[j] = m->jnt_qposadr[jid];
      joint_dof[j] = m->jnt_dofadr[jid];
      lower[j] = m->jnt_range[2 * jid];
      upper[j] = m->jnt_range[2 * jid + 1];
      q_default[j] = g1::kJoints[j].default_rad;
    }
    // default-pose geometry, for height scaling and ground alignment
    mj_kinematics(m, d.get());
    auto pos = [&](const char* name) {
      const int b = sim::require_id(m, mjOBJ_BODY, name);
      return Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    };
    // The human pelvis keypoint is the hip-joint centre; the G1's pelvis origin sits ~13 cm above
    // its hip joints. Track the pelvis at the midpoint of its hip-roll joints instead.
    for (auto& off : point_offset) off.setZero();
    point_offset[0] = 0.5 * (pos("left_hip_roll_link") + pos("right_hip_roll_link")) -
                      pos("pelvis");  // default pose: pelvis frame = world
    robot_leg_m = (pos("left_hip_roll_link") - pos("left_knee_link")).norm() +
                  (pos("left_knee_link") - pos("left_ankle_roll_link")).norm();
    const double sole = std::min(box_bottom(m, d.get(), feet.geom[0]), box_bottom(m, d.get(), feet.geom[1]));
    robot_ankle_height_m = pos("left_ankle_roll_link").z() - sole;
    for (int t = 0; t < kNumTargets; ++t) {
      jp[t].resize(3, kNv);
      jr[t].resize(3, kNv);
    }
    jac.resize(3, kNv);
    robot_arm_m = (pos("left_shoulder_roll_link") - pos("left_elbow_link")).norm() +
                  (pos("left_elbow_link") - pos("left_wrist_roll_link")).norm();
  }

  void clamp_joints(double* qpos) const {
    for (std::size_t j = 0; j < g1::kNumJoints; ++j)
      qpos[joint_qpos[j]] = std::clamp(qpos[joint_qpos[j]], lower[j], upper[j]);
  }

  // Gauss-Newton on the weighted targets; returns the mean position residual of stage 2.
  double solve(const std::array<Vector3d, kNumKeypoints>& kp, const std::array<Quaterniond, 5>& frames,
               const std::array<bool, 2>& planted, const double* q_prev, int iterations) {
    Eigen::Matrix<double, kNv, kNv> h;
    Eigen::Matrix<double, kNv, 1> g;
    double residual = 0;
    for (int it = 0; it < iterations; ++it) {
      const bool stage2 = it >= iterations / 2;
      mj_kinematics(m, d.get());
      mj_comPos(m, d.get());
      h.setZero();
      g.setZero();
      residual = 0;
      int counted = 0;
      for (int t = 0; t < kNumTargets; ++t) {
        // the tracked point: the body origin plus its offset (the pelvis is tracked at its hip centre)
        const int b = body_id[t];
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rot(d->xmat + 9 * b);
        point[t] = Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]) + rot * point_offset[t];
        mj_jac(m, d.get(), jp[t].data(), jr[t].data(), point[t].data(), b);
      }
      for (int t = 0; t < kNumTargets; ++t) {
        const BodyTarget& bt = kTargets[t];
        double wp = stage2 ? bt.pos_w2 : bt.pos_w1;
        double wr = stage2 ? bt.rot_w2 : bt.rot_w1;
        const bool foot = bt.frame == FrameKind::kLeftFoot || bt.frame == FrameKind::kRightFoot;
        if (foot && planted[bt.frame == FrameKind::kLeftFoot ? 0 : 1]) {
          wp *= 10.0;  // a planted foot must not slide
          wr *= 2.0;
        }
        if (wp > 0 && bt.keypoint >= 0) {
          Vector3d e;
          if (bt.base < 0) {
            e = kp[static_cast<std::size_t>(bt.keypoint)] - point[t];
            jac = jp[t];
          } else {
            const Vector3d bone =
                kp[static_cast<std::size_t>(bt.keypoint)] - kp[static_cast<std::size_t>(kTargets[bt.base].keypoint)];
            e = point[bt.base] + limb_scale * bone - point[t];
            jac = jp[t] - jp[bt.base];
          }
          h.noalias() += (wp * wp) * jac.transpose() * jac;
          g.noalias() += (wp * wp) * jac.transpose() * e;
          if (stage2) {
            residual += e.norm();
            ++counted;
            last_error[t] = e.norm();
          }
        }
        if (wr > 0 && bt.frame != FrameKind::kNone) {
          const double* q = d->xquat + 4 * body_id[t];
          const Vector3d e =
              rotation_error(frames[static_cast<std::size_t>(bt.frame)], Quaterniond(q[0], q[1], q[2], q[3]));
          h.noalias() += (wr * wr) * jr[t].transpose() * jr[t];
          g.noalias() += (wr * wr) * jr[t].transpose() * e;
        }
      }
      for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
        const int v = joint_dof[j];
        const double q = d->qpos[joint_qpos[j]];
        const double ws = q_prev ? o.smooth_weight : 0.0;
        h(v, v) += ws * ws + o.posture_weight * o.posture_weight;
        g(v) += ws * ws * (q_prev ? q_prev[joint_qpos[j]] - q : 0.0) +
                o.posture_weight * o.posture_weight * (q_default[j] - q);
      }
      h.diagonal().array() += o.damping;
      Eigen::Matrix<double, kNv, 1> dq = h.ldlt().solve(g);
      // Joints at a limit that the step would push further are held there and the step solved
      // again (one active-set pass): otherwise clamping eats the step and planted feet drift.
      bool locked = false;
      for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
        const int v = joint_dof[j];
        const double q = d->qpos[joint_qpos[j]];
        if ((q <= lower[j] + 1e-9 && dq(v) < 0) || (q >= upper[j] - 1e-9 && dq(v) > 0)) {
          h.row(v).setZero();
          h.col(v).setZero();
          h(v, v) = 1.0;
          g(v) = 0.0;
          locked = true;
        }
      }
      if (locked) dq = h.ldlt().solve(g);
      // trust region: a Gauss-Newton step beyond 0.3 rad (or m) per coordinate is not trusted
      const double biggest = dq.cwiseAbs().maxCoeff();
      if (biggest > 0.3) dq *= 0.3 / biggest;
      mj_integratePos(m, d->qpos, dq.data(), 1.0);
      clamp_joints(d->qpos);
      if (counted > 0) residual /= counted;
    }
    return residual;
  }

  motion::RobotMotion run(const motion::HumanMotion& input, RetargetReport* report) {
    const auto wall0 = std::chrono::steady_clock::now();
    input.validate("retarget input");
    if (input.num_frames() < 2) throw std::invalid_argument("retarget: the input has fewer than 2 frames");
    const Skeleton skeleton = detect_skeleton(input);
    const auto idx = keypoint_indices(input, skeleton);
    const motion::HumanMotion human = std::abs(input.fps - o.fps) < 1e-9 ? input : motion::resample(input, o.fps);
    const int n = human.num_frames();
    const auto nn = static_cast<std::size_t>(n);

    // keypoints per frame, in metres
    std::vector<std::array<Vector3d, kNumKeypoints>> kp(nn);
    for (std::size_t f = 0; f < nn; ++f) {
      for (int k = 0; k < kNumKeypoints; ++k)
        kp[f][static_cast<std::size_t>(k)] =
            human.positions[f][static_cast<std::size_t>(idx[static_cast<std::size_t>(k)])];
    }

    // height scaling: robot leg length over the human's (mean over the clip, both legs)
    double scale = o.height_scale;
    if (scale <= 0) {
      double leg = 0;
      for (const auto& p : kp) {
        leg += (p[kLeftHip] - p[kLeftKnee]).norm() + (p[kLeftKnee] - p[kLeftAnkle]).norm();
        leg += (p[kRightHip] - p[kRightKnee]).norm() + (p[kRightKnee] - p[kRightAnkle]).norm();
      }
      leg /= 2.0 * n;
      if (!(leg > 0.1)) throw std::invalid_argument("retarget: the human legs are shorter than 10 cm");
      scale = robot_leg_m / leg;
    }
    for (auto& p : kp) {
      for (auto& x : p) x *= scale;
    }
    double arm = 0;
    for (const auto& p : kp) {
      arm += (p[kLeftShoulder] - p[kLeftElbow]).norm() + (p[kLeftElbow] - p[kLeftWrist]).norm();
      arm += (p[kRightShoulder] - p[kRightElbow]).norm() + (p[kRightElbow] - p[kRightWrist]).norm();
    }
    arm /= 2.0 * n;
    limb_scale = arm > 0.05 ? robot_arm_m / arm : 1.0;

    // foot plants (from the human ankles), and the human's standing ankle height
    std::array<std::vector<bool>, 2> stance;
    for (int s = 0; s < 2; ++s) {
      std::vector<Vector3d> ankle(nn);
      for (std::size_t f = 0; f < nn; ++f) ankle[f] = kp[f][s == 0 ? kLeftAnkle : kRightAnkle];
      stance[static_cast<std::size_t>(s)] = detect_stance(ankle, o.fps, o);
    }
    if (o.ground_align) {
      // Shift every target so a planted human ankle sits at the robot's standing ankle height:
      // the human's ankle rests higher above its sole than the G1's does.
      std::vector<double> planted_z;
      for (int s = 0; s < 2; ++s) {
        for (std::size_t f = 0; f < nn; ++f) {
          if (stance[static_cast<std::size_t>(s)][f]) planted_z.push_back(kp[f][s == 0 ? kLeftAnkle : kRightAnkle].z());
        }
      }
      if (planted_z.empty()) {
        for (std::size_t f = 0; f < nn; ++f)
          planted_z.push_back(std::min(kp[f][kLeftAnkle].z(), kp[f][kRightAnkle].z()));
      }
      std::sort(planted_z.begin(), planted_z.end());
      const double rest = planted_z[planted_z.size() / 10];  // 10th percentile: the floor, not a box top
      const double dz = robot_ankle_height_m - rest;
      if (report) {
        report->floor_ankle_m = rest / scale;
        for (int s = 0; s < 2; ++s) {
          auto& out = report->planted_ankles_m[static_cast<std::size_t>(s)];
          out.clear();
          for (std::size_t f = 0; f < nn; ++f) {
            if (stance[static_cast<std::size_t>(s)][f]) out.push_back(kp[f][s == 0 ? kLeftAnkle : kRightAnkle] / scale);
          }
        }
      }
      for (auto& p : kp) {
        for (auto& x : p) x.z() += dz;
      }
    }

    // per plant: hold the foot flat where the plant began, with the heading it began with
    std::array<std::vector<Vector3d>, 2> anchor;
    std::array<std::vector<double>, 2> anchor_yaw, foot_pitch, swing_yaw, swing_pitch;
    std::array<double, 2> rest_elevation{};
    for (int s = 0; s < 2; ++s) {
      const auto ss = static_cast<std::size_t>(s);
      const int ankle = s == 0 ? kLeftAnkle : kRightAnkle, toe = s == 0 ? kLeftToe : kRightToe;
      anchor[ss].assign(nn, Vector3d::Zero());
      anchor_yaw[ss].assign(nn, 0.0);
      foot_pitch[ss].assign(nn, 0.0);
      std::vector<double> elev_planted, elev_all;
      for (std::size_t f = 0; f < nn; ++f) {
        const Vector3d x0 = kp[f][static_cast<std::size_t>(toe)] - kp[f][static_cast<std::size_t>(ankle)];
        const double e = std::atan2(x0.z(), x0.head<2>().norm());
        elev_all.push_back(e);
        if (stance[ss][f]) elev_planted.push_back(e);
        anchor_yaw[ss][f] = std::atan2(x0.y(), x0.x());
        foot_pitch[ss][f] = e;
      }
      rest_elevation[ss] = median(elev_planted.empty() ? elev_all : elev_planted);
      for (std::size_t f = 0; f < nn; ++f) foot_pitch[ss][f] = rest_elevation[ss] - foot_pitch[ss][f];
      swing_yaw[ss] = anchor_yaw[ss];
      swing_pitch[ss] = foot_pitch[ss];
      for (std::size_t f = 0; f < nn;) {
        if (!stance[ss][f]) {
          anchor[ss][f] = kp[f][static_cast<std::size_t>(ankle)];
          ++f;
          continue;
        }
        // hold the foot where the plant began; a human foot that drifts further than
        // `stance_release_m` from there has really moved: end the plant
        const Vector3d start = kp[f][static_cast<std::size_t>(ankle)];
        const double yaw = anchor_yaw[ss][f];
        std::size_t e = f;
        while (e < nn && stance[ss][e] &&
               (kp[e][static_cast<std::size_t>(ankle)] - start).norm() < o.stance_release_m) {
          anchor[ss][e] = start;
          anchor_yaw[ss][e] = yaw;
          foot_pitch[ss][e] = 0.0;
          ++e;
        }
        for (std::size_t k = e; k < nn && stance[ss][k]; ++k) stance[ss][k] = false;
        f = e;
      }
    }

    motion::RobotMotion out;
    out.fps = o.fps;
    out.root_pos_w.resize(nn);
    out.root_quat_w.resize(nn);
    out.joint_pos.resize(nn);
    std::vector<double> prev(static_cast<std::size_t>(kNq));
    double residual_sum = 0;
    int released_frames = 0;
    std::array<double, kNumTargets> body_error_sum{};
    // Ends foot `s`'s plant at frame f: from there the foot follows the human again.
    auto release = [&](int s, std::size_t f) {
      const auto ss = static_cast<std::size_t>(s);
      const int ankle = s == 0 ? kLeftAnkle : kRightAnkle;
      for (std::size_t k = f; k < nn && stance[ss][k]; ++k) {
        stance[ss][k] = false;
        anchor[ss][k] = kp[k][static_cast<std::size_t>(ankle)];
        anchor_yaw[ss][k] = swing_yaw[ss][k];
        foot_pitch[ss][k] = swing_pitch[ss][k];
      }
    };
    auto solve_frame = [&](std::size_t f) {
      auto targets = kp[f];
      const std::array<bool, 2> planted{o.lock_stance_feet && stance[0][f], o.lock_stance_feet && stance[1][f]};
      if (o.lock_stance_feet) {
        targets[kLeftAnkle] = anchor[0][f];
        targets[kRightAnkle] = anchor[1][f];
      }
      std::array<Quaterniond, 5> frames;
      frames[static_cast<std::size_t>(FrameKind::kNone)] = Quaterniond::Identity();
      frames[static_cast<std::size_t>(FrameKind::kPelvis)] =
          frame_from(targets[kLeftHip] - targets[kRightHip], targets[kSpine] - targets[kPelvis]);
      frames[static_cast<std::size_t>(FrameKind::kChest)] =
          frame_from(targets[kLeftShoulder] - targets[kRightShoulder], targets[kNeck] - targets[kSpine]);
      for (int s = 0; s < 2; ++s) {
        const auto ss = static_cast<std::size_t>(s);
        const double pitch = foot_pitch[ss][f];  // 0 while planted: a planted foot is flat
        frames[static_cast<std::size_t>(s == 0 ? FrameKind::kLeftFoot : FrameKind::kRightFoot)] = Quaterniond(
            Eigen::AngleAxisd(anchor_yaw[ss][f], Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()));
      }
      int iterations = o.iterations;
      if (f == 0) {
        mj_resetDataKeyframe(m, d.get(), default_key);
        const Quaterniond& pq = frames[static_cast<std::size_t>(FrameKind::kPelvis)];
        d->qpos[0] = targets[kPelvis].x();
        d->qpos[1] = targets[kPelvis].y();
        d->qpos[2] = targets[kPelvis].z();
        d->qpos[3] = pq.w();
        d->qpos[4] = pq.x();
        d->qpos[5] = pq.y();
        d->qpos[6] = pq.z();
        iterations = o.first_frame_iterations;
      } else {
        std::copy(prev.begin(), prev.end(), d->qpos);
      }
      return solve(targets, frames, planted, f == 0 ? nullptr : prev.data(), iterations);
    };

    constexpr int kAnkleTarget[2] = {3, 6};  // kTargets rows of the two ankles
    for (std::size_t f = 0; f < nn; ++f) {
      double residual = solve_frame(f);
      // A plant the robot cannot hold (its joint limits or proportions differ from the
      // human's) is ended rather than dragged along: the foot then follows the human.
      bool released = false;
      for (int s = 0; s < 2; ++s) {
        if (o.lock_stance_feet && stance[static_cast<std::size_t>(s)][f] &&
            last_error[kAnkleTarget[s]] > o.stance_hold_m) {
          release(s, f);
          released = true;
          ++released_frames;
        }
      }
      if (released) residual = solve_frame(f);
      residual_sum += residual;
      for (int t = 0; t < kNumTargets; ++t) body_error_sum[static_cast<std::size_t>(t)] += last_error[t];
      std::copy(d->qpos, d->qpos + kNq, prev.begin());
      write_frame(m, d->qpos, out, f);
      if (o.progress) o.progress(static_cast<int>(f) + 1, n);
    }

    // ground alignment: no sole below the ground
    double lowest = 1e9;
    if (o.ground_align) {
      for (std::size_t f = 0; f < nn; ++f) {
        sim::set_qpos(m, d.get(), out, static_cast<int>(f));
        mj_kinematics(m, d.get());
        const double bottom = std::min(box_bottom(m, d.get(), feet.geom[0]), box_bottom(m, d.get(), feet.geom[1]));
        if (bottom < 0) out.root_pos_w[f].z() -= bottom;
      }
    }

    if (report != nullptr) {
      const MotionQuality q = measure_quality(m, out, &stance);
      lowest = q.lowest_sole_m;
      report->skeleton = skeleton;
      report->frames = n;
      report->duration_s = out.duration_s();
      report->scale = scale;
      report->joint_limit_violations = q.joint_limit_violations;
      report->mean_stance_slide_m = q.mean_stance_slide_m;
      report->max_stance_slide_m = q.max_stance_slide_m;
      report->lowest_sole_m = lowest;
      report->mean_keypoint_error_m = residual_sum / n;
      report->body_error_m.clear();
      for (int t = 0; t < kNumTargets; ++t) {
        if (kTargets[t].keypoint >= 0)
          report->body_error_m.emplace_back(kTargets[t].body, body_error_sum[static_cast<std::size_t>(t)] / n);
      }
      double jitter = 0;
      for (std::size_t f = 1; f + 1 < nn; ++f) {
        jitter += (out.joint_pos[f + 1] - 2 * out.joint_pos[f] + out.joint_pos[f - 1]).cwiseAbs().mean();
      }
      report->jitter_rad_s2 = n > 2 ? jitter / (n - 2) * o.fps * o.fps : 0.0;
      report->stance = stance;
      report->released_plants = released_frames;
      report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    }
    return out;
  }
};

Retargeter::Retargeter(const mjModel* model, RetargetOptions options) : impl_(new Impl(model, options)) {}
Retargeter::~Retargeter() { delete impl_; }

motion::RobotMotion Retargeter::retarget(const motion::HumanMotion& human, RetargetReport* report) {
  return impl_->run(human, report);
}

MotionQuality measure_quality(const mjModel* m, const motion::RobotMotion& motion,
                              const std::array<std::vector<bool>, 2>* stance_in) {
  motion.validate("measure_quality");
  const FootGeoms feet = foot_geoms(m);
  sim::DataPtr d = sim::make_data(m);
  const int n = motion.num_frames();
  const auto nn = static_cast<std::size_t>(n);
  MotionQuality q;
  std::array<std::vector<Vector3d>, 2> sole;
  std::array<std::vector<double>, 2> bottom;
  q.lowest_sole_m = 1e9;
  for (std::size_t f = 0; f < nn; ++f) {
    sim::set_qpos(m, d.get(), motion, static_cast<int>(f));
    mj_kinematics(m, d.get());
    for (int s = 0; s < 2; ++s) {
      const double* x = d->site_xpos + 3 * feet.site[s];
      sole[static_cast<std::size_t>(s)].emplace_back(x[0], x[1], x[2]);
      bottom[static_cast<std::size_t>(s)].push_back(box_bottom(m, d.get(), feet.geom[s]));
      q.lowest_sole_m = std::min(q.lowest_sole_m, bottom[static_cast<std::size_t>(s)].back());
    }
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const double v = motion.joint_pos[f][static_cast<Eigen::Index>(j)];
      const int jid = static_cast<int>(j) + 1;
      if (v < m->jnt_range[2 * jid] - 1e-9 || v > m->jnt_range[2 * jid + 1] + 1e-9) ++q.joint_limit_violations;
    }
  }
  std::array<std::vector<bool>, 2> stance;
  if (stance_in != nullptr) {
    stance = *stance_in;
  } else {
    for (int s = 0; s < 2; ++s) {
      const auto ss = static_cast<std::size_t>(s);
      stance[ss].assign(nn, false);
      for (std::size_t f = 1; f < nn; ++f) {
        const double speed = (sole[ss][f] - sole[ss][f - 1]).norm() * motion.fps;
        stance[ss][f] = bottom[ss][f] < q.lowest_sole_m + 0.02 && speed < 0.3;
      }
    }
  }
  double slide_sum = 0;
  for (int s = 0; s < 2; ++s) {
    const auto ss = static_cast<std::size_t>(s);
    if (stance[ss].size() != nn)
      throw std::invalid_argument("measure_quality: stance mask length differs from the motion");
    for (std::size_t f = 1; f < nn; ++f) {
      if (!(stance[ss][f] && stance[ss][f - 1])) continue;
      const double slide = (sole[ss][f] - sole[ss][f - 1]).head<2>().norm();
      slide_sum += slide;
      q.max_stance_slide_m = std::max(q.max_stance_slide_m, slide);
      ++q.stance_frames;
    }
  }
  q.mean_stance_slide_m = q.stance_frames > 0 ? slide_sum / q.stance_frames : 0.0;
  return q;
}

}  // namespace scenebot::retarget
