#pragma once
// The controller's interface (DESIGN.md "The controller's interface"): one observation table
// shared by the simulation environment and the deployed policy service, so the two can never
// disagree on an index. Policy at 50 Hz, physics at 0.005 s (4 steps per action).
//
//   segment              size  contents (frames: _b = root/pelvis frame, _h = heading frame: the root's
//                              yaw only, _w = world)
//   command               57   lower-body (legs + waist, motor order 0-14) reference angles (15) and
//                              velocities (15); head pose in the root frame (position 3 + 6D rotation 6);
//                              left and right wrist poses likewise (2 x 9)
//   arm_command           28   layout 3 on: the arms' (motor order 15-28, wrists included) reference
//                              angles (14) and velocities (14). Layout 2 had none, so each arm kept
//                              a free swivel about its wrist pose (a policy held the arms twisted,
//                              shoulder yaw against wrist roll, 0.4-1.0 rad off)
//   contact_labels        10   the table of contact_labels.hpp: index 2*link + scene, links [l wrist,
//                              r wrist, l foot, r foot, pelvis], scenes [terrain, object]; all zeros =
//                              free-space tracking
//   proprioception        64   joint angles relative to the default pose (29), joint velocities (29),
//                              projected gravity in the root frame (3), root angular velocity _b (3)
//   root_state            12   the global information, only relative to the reference: where the
//                              reference root is, seen from ours, _h (3); the reference root's
//                              orientation in ours as 6D (6); the root's linear velocity _b (3).
//                              Never absolute world x, y or yaw (a policy that sees them memorises
//                              where its clips are). Absent in the Local ablation
//   previous_action       29   the last action (in action units; see the policy's action rule)
//
// The paper states 93 command dimensions without a breakdown; ours is this table (200 in all,
// 188 without the root state; layout 2: 172 and 160), asserted in tests. A policy file records
// its layout version, and everything that builds its observation builds that version's table. The observation is the
// same for a clip moved or turned anywhere in the world (tested). 6D rotation = the first two columns of the rotation
// matrix (Zhou et al.), column-major: [r00 r10 r20 r01 r11 r21].

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::control {

inline constexpr double kPolicyHz = 50.0;
inline constexpr double kPhysicsDt = 0.005;
inline constexpr int kDecimation = 4;
inline constexpr std::size_t kNumLowerBody = 15;  ///< legs (12) + waist (3), motor order 0-14
inline constexpr std::size_t kNumArmJoints = robot::g1::kNumJoints - kNumLowerBody;  ///< motor order 15-28

/// Training and test-time switches of the paper's ablations.
struct Ablation {
  bool no_labels = false;       ///< contact labels zeroed
  bool no_foot_labels = false;  ///< the feet's labels (contact::kFeet, both scenes) zeroed
  bool local = false;           ///< no global information (the root_state segment is absent)
  bool operator==(const Ablation&) const = default;
};

enum class Segment { kCommand, kArmCommand, kContactLabels, kProprioception, kRootState, kPreviousAction };

struct SegmentSpec {
  Segment segment;
  std::string_view name;
  std::size_t size;
};

inline constexpr std::array<SegmentSpec, 6> kSegments{{
    {Segment::kCommand, "command", 57},
    {Segment::kArmCommand, "arm_command", 2 * kNumArmJoints},
    {Segment::kContactLabels, "contact_labels", kNumLabels},
    {Segment::kProprioception, "proprioception", 64},
    {Segment::kRootState, "root_state", 12},
    {Segment::kPreviousAction, "previous_action", robot::g1::kNumJoints},
}};

/// Where each segment sits for one ablation setting and layout version.
struct Layout {
  /// Identifies the layout in policy files and checkpoints: bumps whenever the table changes
  /// (2: the root state relative to the reference, no absolute position or heading; 3: the arms'
  /// joint references). Versions from kOldestVersion on can still be built, so committed policies
  /// of an older layout stay loadable, and a run resumed across a bump keeps its networks.
  static constexpr int kVersion = 3;
  static constexpr int kOldestVersion = 2;

  /// Throws std::invalid_argument for a version outside [kOldestVersion, kVersion].
  explicit Layout(const Ablation& ablation, int version = kVersion);
  std::size_t offset(Segment s) const;  ///< throws std::out_of_range for an absent segment
  bool has(Segment s) const;
  std::size_t size(Segment s) const;
  std::size_t dim() const { return dim_; }
  int version() const { return version_; }

 private:
  std::array<std::size_t, kSegments.size()> offset_{};
  std::array<bool, kSegments.size()> present_{};
  std::size_t dim_ = 0;
  int version_ = kVersion;
};

/// The robot's state as the policy sees it (from the simulator or from state fusion).
struct RobotState {
  Eigen::Matrix<double, robot::g1::kNumJoints, 1> q = Eigen::Matrix<double, robot::g1::kNumJoints, 1>::Zero();  ///< rad
  Eigen::Matrix<double, robot::g1::kNumJoints, 1> dq =
      Eigen::Matrix<double, robot::g1::kNumJoints, 1>::Zero();  ///< rad/s
  Eigen::Vector3d root_pos_w = Eigen::Vector3d::Zero();
  Eigen::Quaterniond root_quat_w = Eigen::Quaterniond::Identity();
  Eigen::Vector3d root_lin_vel_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d root_ang_vel_b = Eigen::Vector3d::Zero();
};

/// The rotation about world z that `q` makes (its yaw alone): the heading frame.
Eigen::Quaterniond heading(const Eigen::Quaterniond& q);

/// The first two columns of R, column-major.
std::array<double, 6> rotation_6d(const Eigen::Quaterniond& q);

/// Whether `ablation` zeroes contact label `label` (label order) in the observation.
constexpr bool label_zeroed(const Ablation& ablation, std::size_t label) {
  return ablation.no_labels || (ablation.no_foot_labels && contact::is_foot(contact::link_of(label)));
}

/// Zeroes, in observations built without label ablations (`obs`: whole observations of `layout`
/// one after another), the labels `ablation` zeroes: what build_observation would have given under
/// it. A demonstration recorded by a labelled controller, read by a run without (foot) labels.
/// Throws std::invalid_argument when `obs` is not a whole number of observations.
void zero_ablated_labels(const Layout& layout, const Ablation& ablation, std::span<float> obs);

/// Fills `out` (layout.dim() floats) from the state, the reference frame and the last action.
/// Returns false, leaving `out` unspecified, when any input is not finite or `out` has the
/// wrong size: callers must then not act (the policy service falls back to its safe command).
bool build_observation(const Layout& layout, const Ablation& ablation, const RobotState& state,
                       const msg::ReferenceFrame& reference, std::span<const float> previous_action,
                       std::span<float> out);

}  // namespace scenebot::control
