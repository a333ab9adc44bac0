#pragma once
// The Unitree G1 29-DoF: joint table in Unitree motor order (= the column order of Unitree's
// motion CSV), from the public figures in shared/reference/g1_joints.md. The MJCF asset
// (common/assets/g1.xml) carries the same numbers; tests check that the two agree.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace scenebot::robot::g1 {

inline constexpr std::size_t kNumJoints = 29;
inline constexpr std::size_t kNumMotors = 35;  ///< LowCmd_/LowState_ slots; 29..34 unused
inline constexpr std::uint8_t kModeMachine29Dof = 5;

struct JointSpec {
  std::string_view name;     ///< MJCF joint name without the "_joint" suffix
  double lower_rad;
  double upper_rad;
  double effort_nm;          ///< Unitree's torque limit
  double armature_kgm2;
  double velocity_rad_s;
  double default_rad;        ///< default standing pose (Unitree RL deploy)
  double hold_kp;            ///< stiff hold gains (Unitree rl_gym column), N*m/rad
  double hold_kd;            ///< N*m*s/rad
};

// kp = armature * (2 pi 10 Hz)^2, kd = 2 * 2.0 * armature * (2 pi 10 Hz): BeyondMimic / mjlab.
inline constexpr double kNaturalFreqRad = 2.0 * 3.14159265358979323846 * 10.0;
inline constexpr double kDampingRatio = 2.0;

inline constexpr std::array<JointSpec, kNumJoints> kJoints{{
    {"left_hip_pitch", -2.5307, 2.8798, 88, 0.010178, 32, -0.1, 100, 2},
    {"left_hip_roll", -0.5236, 2.9671, 88, 0.025102, 20, 0.0, 100, 2},
    {"left_hip_yaw", -2.7576, 2.7576, 88, 0.010178, 32, 0.0, 100, 2},
    {"left_knee", -0.087267, 2.8798, 139, 0.025102, 20, 0.3, 150, 4},
    {"left_ankle_pitch", -0.87267, 0.5236, 50, 0.007219, 37, -0.2, 40, 2},
    {"left_ankle_roll", -0.2618, 0.2618, 50, 0.007219, 37, 0.0, 40, 2},
    {"right_hip_pitch", -2.5307, 2.8798, 88, 0.010178, 32, -0.1, 100, 2},
    {"right_hip_roll", -2.9671, 0.5236, 88, 0.025102, 20, 0.0, 100, 2},
    {"right_hip_yaw", -2.7576, 2.7576, 88, 0.010178, 32, 0.0, 100, 2},
    {"right_knee", -0.087267, 2.8798, 139, 0.025102, 20, 0.3, 150, 4},
    {"right_ankle_pitch", -0.87267, 0.5236, 50, 0.007219, 37, -0.2, 40, 2},
    {"right_ankle_roll", -0.2618, 0.2618, 50, 0.007219, 37, 0.0, 40, 2},
    {"waist_yaw", -2.618, 2.618, 88, 0.010178, 32, 0.0, 300, 3},
    {"waist_roll", -0.52, 0.52, 50, 0.007219, 37, 0.0, 300, 3},
    {"waist_pitch", -0.52, 0.52, 50, 0.007219, 37, 0.0, 300, 3},
    {"left_shoulder_pitch", -3.0892, 2.6704, 25, 0.003610, 37, 0.0, 100, 2},
    {"left_shoulder_roll", -1.5882, 2.2515, 25, 0.003610, 37, 0.0, 100, 2},
    {"left_shoulder_yaw", -2.618, 2.618, 25, 0.003610, 37, 0.0, 50, 2},
    {"left_elbow", -1.0472, 2.0944, 25, 0.003610, 37, 0.0, 50, 2},
    {"left_wrist_roll", -1.97222, 1.97222, 25, 0.003610, 37, 0.0, 20, 1},
    {"left_wrist_pitch", -1.61443, 1.61443, 5, 0.004250, 22, 0.0, 20, 1},
    {"left_wrist_yaw", -1.61443, 1.61443, 5, 0.004250, 22, 0.0, 20, 1},
    {"right_shoulder_pitch", -3.0892, 2.6704, 25, 0.003610, 37, 0.0, 100, 2},
    {"right_shoulder_roll", -2.2515, 1.5882, 25, 0.003610, 37, 0.0, 100, 2},
    {"right_shoulder_yaw", -2.618, 2.618, 25, 0.003610, 37, 0.0, 50, 2},
    {"right_elbow", -1.0472, 2.0944, 25, 0.003610, 37, 0.0, 50, 2},
    {"right_wrist_roll", -1.97222, 1.97222, 25, 0.003610, 37, 0.0, 20, 1},
    {"right_wrist_pitch", -1.61443, 1.61443, 5, 0.004250, 22, 0.0, 20, 1},
    {"right_wrist_yaw", -1.61443, 1.61443, 5, 0.004250, 22, 0.0, 20, 1},
}};

/// Training stiffness (BeyondMimic/mjlab): armature * wn^2, N*m/rad.
constexpr double training_kp(std::size_t joint) { return kJoints[joint].armature_kgm2 * kNaturalFreqRad * kNaturalFreqRad; }
/// Training damping: 2 * zeta * armature * wn, N*m*s/rad.
constexpr double training_kd(std::size_t joint) { return 2.0 * kDampingRatio * kJoints[joint].armature_kgm2 * kNaturalFreqRad; }
/// Policy action scale, 0.25 * tau_max / kp (BeyondMimic): q* = default + action_scale * a.
constexpr double action_scale(std::size_t joint) { return 0.25 * kJoints[joint].effort_nm / training_kp(joint); }

/// Key links (DESIGN.md): contact-label links plus torso, as MJCF body names.
inline constexpr std::string_view kPelvis = "pelvis";
inline constexpr std::string_view kTorso = "torso_link";
inline constexpr std::string_view kLeftFoot = "left_ankle_roll_link";
inline constexpr std::string_view kRightFoot = "right_ankle_roll_link";
inline constexpr std::string_view kLeftWrist = "left_wrist_yaw_link";
inline constexpr std::string_view kRightWrist = "right_wrist_yaw_link";

/// Path of an asset of common/ (g1.xml, g1_flat.xml). SCENEBOT_ASSET_DIR in the environment
/// overrides the build-time location (for installed binaries).
std::string asset_path(std::string_view file);

}  // namespace scenebot::robot::g1
