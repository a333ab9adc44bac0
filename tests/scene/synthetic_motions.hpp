#pragma once
// Synthetic G1 motions with known scenes, for the reconstruction's tests (scene_test and the
// per-stage scene_stages_test).

#include <algorithm>
#include <cmath>

#include "scenebot/motion/motion.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::test {

using motion::RobotMotion;

inline motion::JointVector default_pose() {
  motion::JointVector q;
  for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j)
    q[static_cast<Eigen::Index>(j)] = robot::g1::kJoints[j].default_rad;
  return q;
}

// Default-pose root height: the soles at z 0.
inline constexpr double kStandHeight = 0.7842;

// The G1 standing still on a platform of height h for 2 s, then stepping down sideways (moving
// through the air off the platform's footprint) and standing on the floor.
inline RobotMotion stand_on_platform(double h) {
  RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < 200; ++f) {
    const double t = f / m.fps;
    double x = 0, z = kStandHeight + h;
    if (t > 2.0 && t <= 3.0) {  // a smooth move: 1 m sideways, down to the floor
      const double s = 0.5 - 0.5 * std::cos(M_PI * (t - 2.0));
      x = 1.0 * s;
      z = kStandHeight + h * (1 - s) + 0.15 * std::sin(M_PI * s);
    } else if (t > 3.0) {
      x = 1.0;
      z = kStandHeight;
    }
    m.root_pos_w.emplace_back(x, 0.0, z);
    m.root_quat_w.emplace_back(Eigen::Quaterniond::Identity());
    m.joint_pos.push_back(default_pose());
  }
  return m;
}

// Carrying: the arms open, close in on a box (shoulder roll, 0.5-1 s), then the root walks 1.5 m
// forward while rising 10 cm (1-4 s) and stands.
inline RobotMotion carry() {
  RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < 250; ++f) {
    const double t = f / m.fps;
    motion::JointVector q = default_pose();
    const double open = 0.25 * std::clamp((1.0 - t) / 0.5, 0.0, 1.0);  // 0.25 rad open, closed by 1 s
    q[16] = open;                                                      // left shoulder roll (+ opens to the left)
    q[23] = -open;                                                     // right shoulder roll
    const double s = std::clamp((t - 1.0) / 3.0, 0.0, 1.0);
    m.root_pos_w.emplace_back(1.5 * s, 0.0, kStandHeight + 0.10 * std::sin(M_PI * s));
    m.root_quat_w.emplace_back(Eigen::Quaterniond::Identity());
    m.joint_pos.push_back(q);
  }
  return m;
}

}  // namespace scenebot::test
