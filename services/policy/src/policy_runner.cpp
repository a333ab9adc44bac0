#include "scenebot/services/policy_runner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace scenebot::services {

namespace g1 = robot::g1;

control::RobotState robot_state(const msg::JointState& joints, const msg::RootState& root) {
  control::RobotState s;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    s.q[static_cast<Eigen::Index>(j)] = joints.q[j];
    s.dq[static_cast<Eigen::Index>(j)] = joints.dq[j];
  }
  s.root_pos_w = Eigen::Vector3d(root.position_w[0], root.position_w[1], root.position_w[2]);
  s.root_quat_w = Eigen::Quaterniond(root.quat_wxyz[0], root.quat_wxyz[1], root.quat_wxyz[2], root.quat_wxyz[3]);
  s.root_lin_vel_w = Eigen::Vector3d(root.lin_vel_w[0], root.lin_vel_w[1], root.lin_vel_w[2]);
  s.root_ang_vel_b = Eigen::Vector3d(root.ang_vel_b[0], root.ang_vel_b[1], root.ang_vel_b[2]);
  return s;
}

PolicyRunner::PolicyRunner(control::Policy policy)
    : policy_(std::move(policy)),
      layout_(policy_.layout()),
      observation_(layout_.dim()),
      action_(g1::kNumJoints),
      previous_(g1::kNumJoints, 0.0f) {
  if (policy_.obs_dim() != static_cast<int>(layout_.dim()) || policy_.act_dim() != static_cast<int>(g1::kNumJoints)) {
    throw std::invalid_argument("policy: " + std::to_string(policy_.obs_dim()) + " inputs and " +
                                std::to_string(policy_.act_dim()) + " actions, its layout needs " +
                                std::to_string(layout_.dim()) + " and " + std::to_string(g1::kNumJoints));
  }
  policy_.actor().reserve(workspace_);
}

void PolicyRunner::reset() { std::fill(previous_.begin(), previous_.end(), 0.0f); }

bool PolicyRunner::step(const control::RobotState& state, const msg::ReferenceFrame& reference,
                        msg::JointTargets& out) noexcept {
  if (!control::build_observation(layout_, policy_.ablation(), state, reference, previous_, observation_)) return false;
  policy_.act(observation_.data(), action_.data(), workspace_);
  if (!std::all_of(action_.begin(), action_.end(), [](float a) { return std::isfinite(a); })) return false;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    out.q[j] =
        static_cast<float>(control::action_to_target(policy_.action_rule(), j, action_[j], reference.joint_pos[j]));
    out.kp[j] = static_cast<float>(g1::training_kp(j));
    out.kd[j] = static_cast<float>(g1::training_kd(j));
  }
  previous_ = action_;
  return true;
}

}  // namespace scenebot::services
