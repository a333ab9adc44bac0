#include "scenebot/sim/motion_kinematics.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace scenebot::sim {

void set_qpos(const mjModel* model, mjData* data, const motion::RobotMotion& motion, int frame) {
  const auto f = static_cast<std::size_t>(frame);
  const Eigen::Vector3d& p = motion.root_pos_w[f];
  const Eigen::Quaterniond& q = motion.root_quat_w[f];
  double* qpos = data->qpos;
  qpos[0] = p.x();
  qpos[1] = p.y();
  qpos[2] = p.z();
  qpos[3] = q.w();
  qpos[4] = q.x();
  qpos[5] = q.y();
  qpos[6] = q.z();
  for (std::size_t i = 0; i < robot::g1::kNumJoints; ++i)
    qpos[model->jnt_qposadr[i + 1]] = motion.joint_pos[f][static_cast<Eigen::Index>(i)];
}

Eigen::Vector3d angular_velocity(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double dt) {
  Eigen::Quaterniond dq = q1 * q0.conjugate();
  if (dq.w() < 0) dq.coeffs() = -dq.coeffs();  // shortest arc
  const Eigen::AngleAxisd aa(dq.normalized());
  return aa.axis() * (aa.angle() / dt);
}

motion::BodyTrajectories forward_kinematics(const mjModel* model, const motion::RobotMotion& motion) {
  if (model->njnt < static_cast<int>(robot::g1::kNumJoints) + 1 || model->jnt_type[0] != mjJNT_FREE) {
    throw std::invalid_argument("forward_kinematics: the model is not the G1 (free joint + 29 hinges)");
  }
  motion.validate("forward_kinematics");
  DataPtr data(mj_makeData(model));
  const int frames = motion.num_frames();
  const int nb = model->nbody - 1;
  motion::BodyTrajectories out;
  for (int b = 1; b < model->nbody; ++b) out.body_names.emplace_back(mj_id2name(model, mjOBJ_BODY, b));
  out.pos_w.assign(static_cast<std::size_t>(frames), std::vector<Eigen::Vector3d>(static_cast<std::size_t>(nb)));
  out.quat_w.assign(static_cast<std::size_t>(frames), std::vector<Eigen::Quaterniond>(static_cast<std::size_t>(nb)));
  for (int f = 0; f < frames; ++f) {
    set_qpos(model, data.get(), motion, f);
    mj_kinematics(model, data.get());
    for (int b = 1; b < model->nbody; ++b) {
      const double* x = data->xpos + 3 * b;
      const double* q = data->xquat + 4 * b;
      out.pos_w[static_cast<std::size_t>(f)][static_cast<std::size_t>(b - 1)] = Eigen::Vector3d(x[0], x[1], x[2]);
      out.quat_w[static_cast<std::size_t>(f)][static_cast<std::size_t>(b - 1)] =
          Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    }
  }
  // central differences inside, one-sided at the ends
  const double dt = 1.0 / motion.fps;
  out.lin_vel_w = out.pos_w;
  out.ang_vel_w = out.pos_w;
  out.joint_vel.resize(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    const int a = std::max(0, f - 1), c = std::min(frames - 1, f + 1);
    const double span = (c - a) * dt;
    const auto fa = static_cast<std::size_t>(a), fc = static_cast<std::size_t>(c), ff = static_cast<std::size_t>(f);
    for (std::size_t b = 0; b < static_cast<std::size_t>(nb); ++b) {
      if (span <= 0) {
        out.lin_vel_w[ff][b].setZero();
        out.ang_vel_w[ff][b].setZero();
        continue;
      }
      out.lin_vel_w[ff][b] = (out.pos_w[fc][b] - out.pos_w[fa][b]) / span;
      out.ang_vel_w[ff][b] = angular_velocity(out.quat_w[fa][b], out.quat_w[fc][b], span);
    }
    out.joint_vel[ff] = span > 0 ? motion::JointVector((motion.joint_pos[fc] - motion.joint_pos[fa]) / span)
                                 : motion::JointVector::Zero();
  }
  return out;
}

namespace {

msg::Pose pose_in(const Eigen::Quaterniond& root_q, const Eigen::Vector3d& root_p, const Eigen::Vector3d& p,
                  const Eigen::Quaterniond& q) {
  msg::Pose out;
  const Eigen::Vector3d local = root_q.conjugate() * (p - root_p);
  const Eigen::Quaterniond lq = (root_q.conjugate() * q).normalized();
  for (int k = 0; k < 3; ++k) out.position[static_cast<std::size_t>(k)] = static_cast<float>(local[k]);
  out.quat_wxyz = {static_cast<float>(lq.w()), static_cast<float>(lq.x()), static_cast<float>(lq.y()),
                   static_cast<float>(lq.z())};
  return out;
}

std::size_t body_index(const motion::BodyTrajectories& bodies, std::string_view name) {
  const auto it = std::find(bodies.body_names.begin(), bodies.body_names.end(), name);
  if (it == bodies.body_names.end())
    throw std::invalid_argument("reference frames: no body '" + std::string(name) + "'");
  return static_cast<std::size_t>(it - bodies.body_names.begin());
}

}  // namespace

std::vector<msg::ReferenceFrame> reference_frames(const motion::RobotMotion& m, const motion::BodyTrajectories& bodies,
                                                  const std::vector<std::array<std::uint8_t, 10>>& labels) {
  namespace g1 = robot::g1;
  const auto n = static_cast<std::size_t>(m.num_frames());
  if (!labels.empty() && labels.size() != n)
    throw std::invalid_argument("reference frames: label rows do not match the frames");
  // the head is part of the torso link: its pose stands for the head's
  const std::size_t head = body_index(bodies, g1::kTorso), lw = body_index(bodies, g1::kLeftWrist),
                    rw = body_index(bodies, g1::kRightWrist);
  std::vector<msg::ReferenceFrame> out(n);
  for (std::size_t f = 0; f < n; ++f) {
    msg::ReferenceFrame& r = out[f];
    r.frame_index = static_cast<std::uint32_t>(f);
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      r.joint_pos[j] = static_cast<float>(m.joint_pos[f][static_cast<Eigen::Index>(j)]);
      r.joint_vel[j] = static_cast<float>(bodies.joint_vel[f][static_cast<Eigen::Index>(j)]);
    }
    const Eigen::Vector3d& p = m.root_pos_w[f];
    const Eigen::Quaterniond& q = m.root_quat_w[f];
    for (std::size_t k = 0; k < 3; ++k) {
      r.root_pos_w[k] = static_cast<float>(p[static_cast<Eigen::Index>(k)]);
      r.root_lin_vel_w[k] = static_cast<float>(bodies.lin_vel_w[f][0][static_cast<Eigen::Index>(k)]);
      r.root_ang_vel_w[k] = static_cast<float>(bodies.ang_vel_w[f][0][static_cast<Eigen::Index>(k)]);
    }
    r.root_quat_wxyz = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
                        static_cast<float>(q.z())};
    r.head_b = pose_in(q, p, bodies.pos_w[f][head], bodies.quat_w[f][head]);
    r.left_wrist_b = pose_in(q, p, bodies.pos_w[f][lw], bodies.quat_w[f][lw]);
    r.right_wrist_b = pose_in(q, p, bodies.pos_w[f][rw], bodies.quat_w[f][rw]);
    if (!labels.empty()) r.contact_labels = labels[f];
  }
  return out;
}

}  // namespace scenebot::sim
