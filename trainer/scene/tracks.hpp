#pragma once
// The reconstruction's first stage, shared with the reference check: where each key link could
// touch things, frame by frame (world frame), and the whole body's centre of mass.
// Private to trainer/scene.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <vector>

#include "scenebot/motion/motion.hpp"
#include "scenebot/scene/scene.hpp"

namespace scenebot::scene {

/// Knees, elbows and mid-shins (0-1, 2-3, 4-5): limbs that must not pass through terrain, thick
/// (SceneConfig::limb_radius_m) where the key links are points.
inline constexpr int kNumExtra = 6;

/// Key-link points per frame: the palms and sole centres are the model's sites; the seat is 10 cm
/// straight below the pelvis origin (the buttocks of a seated G1).
struct Tracks {
  std::vector<std::array<Eigen::Vector3d, kNumLinks>> point;                ///< key-link contact points
  std::vector<std::array<Eigen::Vector3d, kNumExtra>> extra;                ///< knees, elbows, mid-shins
  std::vector<std::array<std::array<Eigen::Vector3d, 4>, 2>> sole_corners;  ///< per foot, the sole's corners
  std::vector<std::array<double, 2>> foot_lowest;                           ///< lowest corner of each foot box
  std::vector<Eigen::Vector3d> com;                                         ///< whole-body centre of mass
  std::vector<double> pelvis_yaw;                                           ///< heading of the pelvis (rad)
};

/// The tracks of `motion` on our G1 (`m` = g1.xml or a scene that includes it).
Tracks track(const mjModel* m, const motion::RobotMotion& motion);

}  // namespace scenebot::scene
