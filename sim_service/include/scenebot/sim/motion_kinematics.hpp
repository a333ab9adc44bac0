#pragma once
// Forward kinematics of G1 motions through MuJoCo: every body's pose and velocity per frame.

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <vector>

#include "scenebot/motion/motion.hpp"
#include "scenebot/msg/scenebot.hpp"

namespace scenebot::sim {

/// Writes frame `f` of the motion into qpos (free joint first, then the 29 joints in motor order).
void set_qpos(const mjModel* model, mjData* data, const motion::RobotMotion& motion, int frame);

/// Positions and orientations of every body but the world, per frame; velocities by central
/// differences (linear: of positions; angular: of orientations in quaternion space, log map).
motion::BodyTrajectories forward_kinematics(const mjModel* model, const motion::RobotMotion& motion);

/// The controller's reference frames of a motion (50 Hz for the policy): joint angles and
/// velocities, root pose and velocities, head (torso link) and wrist poses in the root frame, and
/// the contact labels (`labels` empty: all zeros; else one row per frame). `bodies` is
/// forward_kinematics() of the motion on our G1.
std::vector<msg::ReferenceFrame> reference_frames(const motion::RobotMotion& motion, const motion::BodyTrajectories& bodies,
                                                  const std::vector<std::array<std::uint8_t, 10>>& labels);

/// Angular velocity (world frame) that turns q0 into q1 in dt: log(q1 q0^-1) / dt.
Eigen::Vector3d angular_velocity(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double dt);

}  // namespace scenebot::sim
