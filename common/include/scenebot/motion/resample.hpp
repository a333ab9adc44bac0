#pragma once
// Resampling robot motions in time: linear for positions and joint angles, slerp for rotations.

#include "scenebot/motion/motion.hpp"

namespace scenebot::motion {

/// The motion at `fps`, covering the same duration (the last output frame is at or before the
/// last input frame). Throws std::invalid_argument for fps <= 0.
RobotMotion resample(const RobotMotion& motion, double fps);

/// The same for a skeleton motion (positions linear, orientations slerp).
HumanMotion resample(const HumanMotion& motion, double fps);

}  // namespace scenebot::motion
