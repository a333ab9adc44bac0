#pragma once
// A G1 reference that stands still in the default pose (the MJCF's "default" keyframe, pelvis
// 0.7842 m up), optionally waving the left shoulder: the clip tests and benchmarks track when they
// need no data. With the training gains and no policy the G1 falls off it (an inverted pendulum).

#include <cmath>

#include "scenebot/motion/motion.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::motion {

inline constexpr double kStandingPelvisHeight_m = 0.7842;

/// `frames` frames at 50 Hz; the left shoulder pitch (joint 15) waves `wave_rad` * sin(0.1 f).
inline RobotMotion standing_motion(int frames, double wave_rad = 0.0) {
  RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < frames; ++f) {
    JointVector q;
    for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) q[static_cast<Eigen::Index>(j)] = robot::g1::kJoints[j].default_rad;
    q[15] += wave_rad * std::sin(0.1 * f);
    m.joint_pos.push_back(q);
    m.root_pos_w.emplace_back(0.0, 0.0, kStandingPelvisHeight_m);
    m.root_quat_w.emplace_back(Eigen::Quaterniond::Identity());
  }
  return m;
}

}  // namespace scenebot::motion
