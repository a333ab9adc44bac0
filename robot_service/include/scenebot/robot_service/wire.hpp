#pragma once
// The robot bridge's wire side, pure functions (no DDS, no clock): checking a LowState_, sealing the
// LowCmd_ for a JointCommand, the JointState_ / Imu_ republished from a LowState_, the operator's
// words on rt/scenebot/arm, the heartbeat's lifecycle code. docs/ROBOT_SERVICE.md has the topics.

#include <cstdint>
#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot_service/safety.hpp"

namespace scenebot::robot_service {

/// Why a LowState_ is or is not used.
enum class LowStateVerdict : std::uint8_t { kOk, kBadCrc };

/// kBadCrc when `state.crc` does not match its contents (the sample is dropped and counted; the
/// non-finite check is SafetyController::on_low_state's).
LowStateVerdict check_low_state(const unitree_hg::msg::LowState& state);

/// The sealed LowCmd_ for `command`: motors 0-28 mode 1 (enabled) with q, kp, kd and dq = tau = 0;
/// motors 29-34 all zero (disabled); mode_pr 0 (PR, serial pitch/roll); `mode_machine` echoed from
/// the robot's LowState_ (5 on the 29-DoF G1).
unitree_hg::msg::LowCmd make_low_cmd(const JointCommand& command, std::uint8_t mode_machine);

/// rt/scenebot/joint_state from motors 0-28 (q, dq, tau_est).
scenebot::msg::JointState joint_state_from(const unitree_hg::msg::LowState& state, std::uint64_t stamp_ns,
                                           std::uint64_t seq);
/// rt/scenebot/imu: the pelvis sample from the LowState_'s IMU, the torso sample from rt/secondary_imu
/// (all zeros, quaternion included, until the first one arrives: `torso` empty).
scenebot::msg::Imu imu_from(const unitree_hg::msg::LowState& state,
                            const std::optional<unitree_hg::msg::IMUState>& torso, std::uint64_t stamp_ns);

/// The operator command an rt/scenebot/arm sample carries: its `reason` is the word "arm", "active" or
/// "disarm" (`engage` is not read). Anything else: empty.
std::optional<OperatorCommand> parse_operator_command(const scenebot::msg::EStop& sample);
/// The sample that carries `command` on rt/scenebot/arm.
scenebot::msg::EStop make_operator_command(OperatorCommand command, const std::string& source, std::uint64_t stamp_ns);

/// Health_.state for a safety state (lifecycle codes of idl/scenebot.idl): ZERO_TORQUE, RAMP, HOLD and
/// an operator's DAMPING 1 (inactive), ACTIVE 2 (active), DAMPING after a fault 3 (error).
std::uint8_t health_state(SafetyState state, Fault fault);

/// Reads the `safety:` mapping over `base` (every key optional, unknown keys are errors); throws
/// config::ConfigError "FILE:LINE: field 'safety.x': why". Keys: control_period_ms, watchdog_periods,
/// lowstate_timeout_ms, ramp_s, soft_limit_factor, damping_kd, max_tilt_rad, joint_velocity_factor,
/// gain_limit_factor, auto_active.
SafetyConfig safety_from_yaml(const YAML::Node& node, const std::string& path, SafetyConfig base = {});

}  // namespace scenebot::robot_service
