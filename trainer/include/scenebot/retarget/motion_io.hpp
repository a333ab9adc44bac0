#pragma once
// Any motion file SceneBot reads, by extension or an explicit format: human inputs (BVH, holosoma
// joint-position .npy, OMOMO .pt) and robot inputs (G1 CSV, BeyondMimic/holosoma npz).

#include <mujoco/mujoco.h>

#include <optional>
#include <string>

#include "scenebot/motion/motion.hpp"

namespace scenebot::retarget {

struct LoadedMotion {
  std::string format;                         ///< bvh, csv, npz, npy, pt
  std::optional<motion::HumanMotion> human;   ///< set for human inputs
  std::optional<motion::RobotMotion> robot;   ///< set for robot inputs
  std::optional<motion::ObjectTrack> object;  ///< OMOMO, holosoma _w_obj npz
};

/// `format` empty: from the extension. `fps` <= 0: the format's default (G1 CSV 30, holosoma npy
/// 120, OMOMO 30; BVH and npz carry their own). Throws FormatError / std::invalid_argument.
LoadedMotion load_motion(const std::string& path, std::string format = {}, double fps = 0);

/// The G1 motion of a loaded file at `fps`: human inputs retargeted (default options), robot
/// inputs resampled.
motion::RobotMotion to_robot_motion(const LoadedMotion& loaded, const mjModel* model, double fps = 50.0);

/// Writes a robot motion by extension: .csv (Unitree's 36 columns) or .npz (BeyondMimic layout,
/// with every body's trajectory from forward kinematics on `model`).
void save_robot_motion(const motion::RobotMotion& motion, const std::string& path, const mjModel* model);

}  // namespace scenebot::retarget
