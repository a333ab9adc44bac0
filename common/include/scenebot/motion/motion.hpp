#pragma once
// Motion clips in memory. World frame is Z-up, metres, radians; quaternions are Eigen's (w, x, y, z)
// and are stored w-first in every SceneBot file (Unitree's CSV is the exception: x y z w).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "scenebot/robot/g1.hpp"

namespace scenebot::motion {

/// A file that cannot be read. what() = "FILE:LINE: why" for text, "FILE: byte N: why" for binary.
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A skeleton motion (human mocap, or joint positions from any source), world frame.
struct HumanMotion {
  double fps = 30.0;
  std::vector<std::string> joint_names;
  std::vector<int> parents;  ///< parent joint index, -1 for a root; empty when the source has no hierarchy
  /// positions[frame][joint], metres.
  std::vector<std::vector<Eigen::Vector3d>> positions;
  /// orientations[frame][joint] of each joint's frame in the world; empty for position-only sources.
  std::vector<std::vector<Eigen::Quaterniond>> orientations;

  int num_frames() const { return static_cast<int>(positions.size()); }
  int num_joints() const { return static_cast<int>(joint_names.size()); }
  bool has_orientations() const { return !orientations.empty(); }
  /// Index of a joint by name, or -1.
  int index_of(const std::string& name) const;
  /// Throws FormatError(source + ": ...") on empty, ragged or non-finite data.
  void validate(const std::string& source) const;
};

/// A rigid object's pose over time (e.g. OMOMO's box), world frame.
struct ObjectTrack {
  double fps = 30.0;
  std::vector<Eigen::Vector3d> pos_w;
  std::vector<Eigen::Quaterniond> quat_w;
};

using JointVector = Eigen::Matrix<double, robot::g1::kNumJoints, 1>;

/// A G1 motion: floating base + 29 joint angles in Unitree motor order, one sample per frame.
struct RobotMotion {
  double fps = 50.0;
  std::vector<Eigen::Vector3d> root_pos_w;     ///< pelvis origin
  std::vector<Eigen::Quaterniond> root_quat_w; ///< pelvis orientation
  std::vector<JointVector> joint_pos;          ///< rad

  int num_frames() const { return static_cast<int>(root_pos_w.size()); }
  double duration_s() const { return num_frames() > 1 ? (num_frames() - 1) / fps : 0.0; }
  /// Throws FormatError(source + ": ...") naming the first bad frame: sizes, NaN, non-unit quaternion, fps.
  void validate(const std::string& source) const;
};

/// Every body's trajectory of a RobotMotion (forward kinematics), as BeyondMimic's npz holds it.
struct BodyTrajectories {
  std::vector<std::string> body_names;
  /// [frame][body]
  std::vector<std::vector<Eigen::Vector3d>> pos_w;
  std::vector<std::vector<Eigen::Quaterniond>> quat_w;
  std::vector<std::vector<Eigen::Vector3d>> lin_vel_w;
  std::vector<std::vector<Eigen::Vector3d>> ang_vel_w;
  std::vector<JointVector> joint_vel;  ///< rad/s
};

/// The motion mirrored through the world's x-z plane (left and right swapped): y -> -y, the
/// root's roll and yaw negated, each joint takes its partner's angle (left <-> right), negated for
/// roll and yaw joints. Our G1 is left/right symmetric, so the mirror is a motion of the same
/// robot (tested by forward kinematics): the left/right augmentation of training clips.
RobotMotion mirror(const RobotMotion& m);
/// The joint that `joint` becomes in the mirror, and the sign its angle takes (+1 pitch, -1 roll/yaw).
int mirror_joint(std::size_t joint, double& sign);

}  // namespace scenebot::motion
