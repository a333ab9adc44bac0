#pragma once
// The robot bridge's safety state machine (DESIGN.md "Safety (robot_service)", docs/ROBOT_SERVICE.md):
//
//   ZERO_TORQUE --arm--> RAMP --2 s--> HOLD --fresh targets + "active" armed--> ACTIVE
//        |                 |             |                                       |
//        +---- e-stop -----+--- any fault (e-stop, lost LowState, tilt, joint speed, operator) ---+--> DAMPING
//                                                   ACTIVE only: target watchdog, non-finite target
//   DAMPING --arm (operator; e-stop cleared, fresh LowState, predicates pass)--> RAMP
//
// ACTIVE is the only state that forwards policy targets. Pure and deterministic: every input carries
// its own time (a steady-clock reading the caller makes), nothing here reads a clock, allocates or
// throws after construction. The output is always finite and inside the soft joint ranges.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::robot_service {

/// Steady-clock time since an arbitrary epoch, integer nanoseconds (so timeouts compare exactly).
using Time = std::chrono::nanoseconds;

inline constexpr std::size_t kNumJoints = robot::g1::kNumJoints;

/// The bridge's states, in the order a normal start goes through them.
enum class SafetyState : std::uint8_t {
  kZeroTorque,  ///< every motor limp (kp 0, kd 0); the start state
  kRamp,        ///< linear interpolation from the measured pose to the default pose, hold gains
  kHold,        ///< the default pose with hold gains
  kActive,      ///< policy targets forwarded (clamped)
  kDamping,     ///< kp 0, kd `damping_kd`: the safe resting state after any fault
};
/// "ZERO_TORQUE", "RAMP", "HOLD", "ACTIVE", "DAMPING".
std::string_view to_string(SafetyState state);

/// Why the controller went to DAMPING.
enum class Fault : std::uint8_t {
  kNone,
  kTargetTimeout,    ///< ACTIVE and no fresh targets for `watchdog_periods` control periods
  kNonFiniteTarget,  ///< ACTIVE and a target with a NaN or infinite q, kp or kd
  kEStop,            ///< EStop_ with engage = true (any state)
  kLowStateLost,     ///< RAMP/HOLD/ACTIVE and no LowState for `lowstate_timeout`
  kBadLowState,      ///< RAMP/HOLD/ACTIVE and a LowState with a non-finite motor or IMU value
  kTilt,             ///< RAMP/HOLD/ACTIVE and the pelvis tilted beyond `max_tilt_rad`
  kJointVelocity,    ///< RAMP/HOLD/ACTIVE and a joint faster than its limit x `joint_velocity_factor`
  kOperator,         ///< the operator disarmed (or the service is stopping)
  kBadOutput,        ///< an internal invariant failed: a non-finite command was about to leave
};
/// "none", "target timeout", "non-finite target", "e-stop", ...
std::string_view to_string(Fault fault);

/// Operator requests (docs/ROBOT_SERVICE.md: the words on rt/scenebot/arm).
enum class OperatorCommand : std::uint8_t {
  kArm,     ///< ZERO_TORQUE or DAMPING -> RAMP, if every fault cause has cleared
  kActive,  ///< RAMP or HOLD: allow HOLD -> ACTIVE once fresh targets arrive
  kDisarm,  ///< RAMP, HOLD or ACTIVE -> DAMPING (Fault::kOperator)
};
std::string_view to_string(OperatorCommand command);

/// What became of an operator request.
enum class CommandResult : std::uint8_t {
  kAccepted,
  kNoChange,           ///< nothing to do in this state (arm while armed, disarm while limp, ...)
  kRefusedEStop,       ///< arm while the e-stop is still engaged (clear it with engage = false)
  kRefusedNoLowState,  ///< arm without a LowState younger than `lowstate_timeout`
  kRefusedPredicate,   ///< arm while the last LowState fails a termination predicate (or was non-finite)
  kRefusedNotArmed,    ///< "active" in ZERO_TORQUE or DAMPING: arm first
};
std::string_view to_string(CommandResult result);

/// Tunables, each validated by the SafetyController constructor. The defaults are DESIGN.md's.
struct SafetyConfig {
  Time control_period{std::chrono::milliseconds(20)};    ///< the policy's period (50 Hz)
  int watchdog_periods = 3;                              ///< ACTIVE without fresh targets this long -> DAMPING
  Time lowstate_timeout{std::chrono::milliseconds(60)};  ///< no LowState this long -> DAMPING (if driving)
  Time ramp_duration{std::chrono::seconds(2)};           ///< RAMP length
  double soft_limit_factor = 0.95;     ///< targets clamped to this fraction of each range, about its middle
  double damping_kd = 8.0;             ///< N*m*s/rad on every joint in DAMPING
  double max_tilt_rad = 1.0;           ///< angle between the pelvis z axis and the world's up, (0, pi)
  double joint_velocity_factor = 1.0;  ///< |dq| limit = factor x JointSpec::velocity_rad_s
  double gain_limit_factor = 2.0;      ///< kp (kd) clamped to [0, factor x max(hold, training) gain]
  bool auto_active = false;            ///< every arm also arms "active" (tests, --auto-active)

  /// Watchdog timeout = watchdog_periods x control_period (60 ms by default).
  Time watchdog_timeout() const { return control_period * watchdog_periods; }
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// One command for the 29 joints: PD target and gains (dq* = 0, tau_ff = 0 always).
struct JointCommand {
  std::array<float, kNumJoints> q{};   ///< rad
  std::array<float, kNumJoints> kp{};  ///< N*m/rad
  std::array<float, kNumJoints> kd{};  ///< N*m*s/rad
};

/// What the controller has seen, for the heartbeat and the exit line.
struct SafetyCounts {
  std::uint64_t low_states = 0;          ///< accepted LowStates
  std::uint64_t bad_low_states = 0;      ///< LowStates with a non-finite value (dropped)
  std::uint64_t targets = 0;             ///< JointTargets received (all)
  std::uint64_t non_finite_targets = 0;  ///< of which dropped for a non-finite value
  std::uint64_t clamped_q = 0;           ///< target angles pulled into the soft range
  std::uint64_t clamped_gains = 0;       ///< target gains pulled into [0, limit]
  std::uint64_t estops = 0;              ///< EStop_ engage = true received
  std::uint64_t faults = 0;              ///< entries into DAMPING
  std::uint64_t refused_commands = 0;    ///< operator commands refused
};

/// The safety state machine. Copyable and movable (plain data). Feed it every input with the time it
/// arrived, then call tick() once per output command; tick()'s command goes to rt/lowcmd.
class SafetyController final {
 public:
  /// Throws std::invalid_argument if `config` fails validation.
  explicit SafetyController(const SafetyConfig& config = {});

  /// A LowState whose CRC was already checked. Returns false (and drops it) if any of motors 0-28's
  /// q / dq or the IMU quaternion is non-finite; that is a fault while driving.
  bool on_low_state(const unitree_hg::msg::LowState& state, Time now);
  /// A policy command. Non-finite ones are dropped (a fault in ACTIVE); the rest are clamped to the
  /// soft ranges and the gain limits and become the fresh targets.
  void on_targets(const scenebot::msg::JointTargets& targets, Time now);
  /// engage = true: DAMPING from any state, latched; engage = false: clears the latch only.
  void on_estop(bool engage, Time now);
  /// An operator request; see OperatorCommand.
  CommandResult on_operator(OperatorCommand command, Time now);

  /// Runs the time-based transitions (watchdog, lost LowState, RAMP -> HOLD -> ACTIVE) at `now` and
  /// returns the command for that instant (valid until the next call).
  const JointCommand& tick(Time now);

  SafetyState state() const { return state_; }
  /// The cause of the last DAMPING entry (kNone before any).
  Fault fault() const { return fault_; }
  bool estop_engaged() const { return estop_engaged_; }
  bool active_armed() const { return active_armed_; }
  const SafetyCounts& counts() const { return counts_; }
  const SafetyConfig& config() const { return config_; }
  /// The last command tick() returned.
  const JointCommand& command() const { return command_; }

  /// Soft range of joint j: the range scaled by soft_limit_factor about its middle, rad.
  double soft_lower(std::size_t j) const { return soft_lower_[j]; }
  double soft_upper(std::size_t j) const { return soft_upper_[j]; }
  /// Gain limits of joint j (see SafetyConfig::gain_limit_factor).
  double kp_limit(std::size_t j) const { return kp_limit_[j]; }
  double kd_limit(std::size_t j) const { return kd_limit_[j]; }
  /// The pelvis tilt of the last accepted LowState, rad (0 before any).
  double tilt_rad() const { return tilt_rad_; }

 private:
  void enter_damping(Fault fault);
  bool driving() const {
    return state_ == SafetyState::kRamp || state_ == SafetyState::kHold || state_ == SafetyState::kActive;
  }
  bool low_state_fresh(Time now) const { return have_low_state_ && now - low_state_time_ < config_.lowstate_timeout; }
  bool targets_fresh(Time now) const { return have_targets_ && now - target_time_ < config_.watchdog_timeout(); }
  Fault predicate_fault() const;  // the termination predicates on the last accepted LowState
  void fill_command(Time now);
  float soft_clamp(std::size_t j, double q) const;

  SafetyConfig config_;
  std::array<double, kNumJoints> soft_lower_{};
  std::array<double, kNumJoints> soft_upper_{};
  std::array<double, kNumJoints> kp_limit_{};
  std::array<double, kNumJoints> kd_limit_{};
  std::array<double, kNumJoints> dq_limit_{};

  SafetyState state_ = SafetyState::kZeroTorque;
  Fault fault_ = Fault::kNone;
  bool estop_engaged_ = false;
  bool active_armed_ = false;

  bool have_low_state_ = false;
  bool low_state_finite_ = true;
  Time low_state_time_{};
  std::array<double, kNumJoints> measured_q_{};
  std::array<double, kNumJoints> measured_dq_{};
  double tilt_rad_ = 0;

  bool have_targets_ = false;
  Time target_time_{};
  JointCommand targets_{};  // clamped

  Time ramp_start_{};
  std::array<double, kNumJoints> ramp_from_q_{};

  SafetyCounts counts_{};
  JointCommand command_{};
};

}  // namespace scenebot::robot_service
