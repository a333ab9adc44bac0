#include "scenebot/robot_service/safety.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace scenebot::robot_service {
namespace {

namespace g1 = robot::g1;

bool finite(float v) { return std::isfinite(v); }

}  // namespace

std::string_view to_string(SafetyState state) {
  switch (state) {
    case SafetyState::kZeroTorque:
      return "ZERO_TORQUE";
    case SafetyState::kRamp:
      return "RAMP";
    case SafetyState::kHold:
      return "HOLD";
    case SafetyState::kActive:
      return "ACTIVE";
    case SafetyState::kDamping:
      return "DAMPING";
  }
  return "?";
}

std::string_view to_string(Fault fault) {
  switch (fault) {
    case Fault::kNone:
      return "none";
    case Fault::kTargetTimeout:
      return "target timeout";
    case Fault::kNonFiniteTarget:
      return "non-finite target";
    case Fault::kEStop:
      return "e-stop";
    case Fault::kLowStateLost:
      return "lowstate lost";
    case Fault::kBadLowState:
      return "non-finite lowstate";
    case Fault::kTilt:
      return "tilt";
    case Fault::kJointVelocity:
      return "joint velocity";
    case Fault::kOperator:
      return "operator";
    case Fault::kBadOutput:
      return "non-finite output";
  }
  return "?";
}

std::string_view to_string(OperatorCommand command) {
  switch (command) {
    case OperatorCommand::kArm:
      return "arm";
    case OperatorCommand::kActive:
      return "active";
    case OperatorCommand::kDisarm:
      return "disarm";
  }
  return "?";
}

std::string_view to_string(CommandResult result) {
  switch (result) {
    case CommandResult::kAccepted:
      return "accepted";
    case CommandResult::kNoChange:
      return "no change";
    case CommandResult::kRefusedEStop:
      return "refused: e-stop engaged";
    case CommandResult::kRefusedNoLowState:
      return "refused: no fresh lowstate";
    case CommandResult::kRefusedPredicate:
      return "refused: lowstate fails a termination predicate";
    case CommandResult::kRefusedNotArmed:
      return "refused: not armed";
  }
  return "?";
}

void SafetyConfig::validate() const {
  auto fail = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("safety." + field + ": " + why);
  };
  if (control_period <= Time::zero()) fail("control_period", "must be positive");
  if (watchdog_periods < 1 || watchdog_periods > 100) fail("watchdog_periods", "must be in [1, 100]");
  if (lowstate_timeout <= Time::zero()) fail("lowstate_timeout", "must be positive");
  if (ramp_duration <= Time::zero()) fail("ramp_duration", "must be positive");
  if (!(soft_limit_factor > 0 && soft_limit_factor <= 1)) fail("soft_limit_factor", "must be in (0, 1]");
  if (!(damping_kd >= 0 && damping_kd <= 50)) fail("damping_kd", "must be in [0, 50] N*m*s/rad");
  if (!(max_tilt_rad > 0 && max_tilt_rad < 3.14159265358979323846)) fail("max_tilt_rad", "must be in (0, pi)");
  if (!(joint_velocity_factor > 0 && joint_velocity_factor <= 10)) fail("joint_velocity_factor", "must be in (0, 10]");
  if (!(gain_limit_factor >= 1 && gain_limit_factor <= 10)) fail("gain_limit_factor", "must be in [1, 10]");
}

SafetyController::SafetyController(const SafetyConfig& config) : config_(config) {
  config_.validate();
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const auto& spec = g1::kJoints[j];
    const double mid = 0.5 * (spec.lower_rad + spec.upper_rad);
    const double half = 0.5 * (spec.upper_rad - spec.lower_rad) * config_.soft_limit_factor;
    soft_lower_[j] = mid - half;
    soft_upper_[j] = mid + half;
    kp_limit_[j] = config_.gain_limit_factor * std::max(spec.hold_kp, g1::training_kp(j));
    kd_limit_[j] = config_.gain_limit_factor * std::max(spec.hold_kd, g1::training_kd(j));
    dq_limit_[j] = config_.joint_velocity_factor * spec.velocity_rad_s;
    // the default pose must be a legal target: RAMP and HOLD command it unclamped
    if (spec.default_rad < soft_lower_[j] || spec.default_rad > soft_upper_[j]) {
      throw std::invalid_argument("safety.soft_limit_factor: the default pose of joint " + std::string(spec.name) +
                                  " lies outside its soft range");
    }
  }
  fill_command(Time::zero());
}

float SafetyController::soft_clamp(std::size_t j, double q) const {
  return static_cast<float>(std::clamp(q, soft_lower_[j], soft_upper_[j]));
}

bool SafetyController::on_low_state(const unitree_hg::msg::LowState& state, Time now) {
  bool ok = true;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    ok = ok && finite(state.motor_state[j].q) && finite(state.motor_state[j].dq);
  }
  const auto& quat = state.imu_state.quaternion;
  for (float v : quat) ok = ok && finite(v);
  const double norm = ok ? std::sqrt(double(quat[0]) * quat[0] + double(quat[1]) * quat[1] + double(quat[2]) * quat[2] +
                                     double(quat[3]) * quat[3])
                         : 0.0;
  ok = ok && norm > 0.5;  // an all-zero quaternion is no orientation
  if (!ok) {
    ++counts_.bad_low_states;
    low_state_finite_ = false;
    if (driving()) enter_damping(Fault::kBadLowState);
    return false;
  }
  ++counts_.low_states;
  have_low_state_ = true;
  low_state_finite_ = true;
  low_state_time_ = now;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    measured_q_[j] = state.motor_state[j].q;
    measured_dq_[j] = state.motor_state[j].dq;
  }
  // tilt = angle between the pelvis z axis and world up = acos of the projected gravity's -z
  const Eigen::Quaterniond q_wb(quat[0] / norm, quat[1] / norm, quat[2] / norm, quat[3] / norm);
  const Eigen::Vector3d gravity_b = q_wb.conjugate() * Eigen::Vector3d(0, 0, -1);
  tilt_rad_ = std::acos(std::clamp(-gravity_b.z(), -1.0, 1.0));
  if (driving()) {
    if (const Fault f = predicate_fault(); f != Fault::kNone) enter_damping(f);
  }
  return true;
}

Fault SafetyController::predicate_fault() const {
  if (!low_state_finite_) return Fault::kBadLowState;
  if (tilt_rad_ > config_.max_tilt_rad) return Fault::kTilt;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (std::fabs(measured_dq_[j]) > dq_limit_[j]) return Fault::kJointVelocity;
  }
  return Fault::kNone;
}

void SafetyController::on_targets(const scenebot::msg::JointTargets& targets, Time now) {
  ++counts_.targets;
  bool ok = true;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    ok = ok && finite(targets.q[j]) && finite(targets.kp[j]) && finite(targets.kd[j]);
  }
  if (!ok) {
    ++counts_.non_finite_targets;
    have_targets_ = false;  // a broken policy must send a good target before it counts as fresh again
    if (state_ == SafetyState::kActive) enter_damping(Fault::kNonFiniteTarget);
    return;
  }
  bool q_clamped = false, gains_clamped = false;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    targets_.q[j] = soft_clamp(j, targets.q[j]);
    q_clamped = q_clamped || targets_.q[j] != targets.q[j];
    targets_.kp[j] = static_cast<float>(std::clamp(double(targets.kp[j]), 0.0, kp_limit_[j]));
    targets_.kd[j] = static_cast<float>(std::clamp(double(targets.kd[j]), 0.0, kd_limit_[j]));
    gains_clamped = gains_clamped || targets_.kp[j] != targets.kp[j] || targets_.kd[j] != targets.kd[j];
  }
  if (q_clamped) ++counts_.clamped_q;
  if (gains_clamped) ++counts_.clamped_gains;
  have_targets_ = true;
  target_time_ = now;
}

void SafetyController::on_estop(bool engage, Time /*now*/) {
  if (!engage) {
    estop_engaged_ = false;  // re-arming stays the operator's call
    return;
  }
  ++counts_.estops;
  estop_engaged_ = true;
  if (state_ != SafetyState::kDamping) enter_damping(Fault::kEStop);
}

CommandResult SafetyController::on_operator(OperatorCommand command, Time now) {
  CommandResult result = CommandResult::kNoChange;
  switch (command) {
    case OperatorCommand::kArm:
      if (state_ != SafetyState::kZeroTorque && state_ != SafetyState::kDamping) break;
      if (estop_engaged_) {
        result = CommandResult::kRefusedEStop;
      } else if (!low_state_fresh(now)) {
        result = CommandResult::kRefusedNoLowState;
      } else if (predicate_fault() != Fault::kNone) {
        result = CommandResult::kRefusedPredicate;
      } else {
        state_ = SafetyState::kRamp;
        ramp_start_ = now;
        ramp_from_q_ = measured_q_;
        active_armed_ = config_.auto_active;
        result = CommandResult::kAccepted;
      }
      break;
    case OperatorCommand::kActive:
      if (state_ == SafetyState::kRamp || state_ == SafetyState::kHold) {
        result = active_armed_ ? CommandResult::kNoChange : CommandResult::kAccepted;
        active_armed_ = true;
      } else if (state_ != SafetyState::kActive) {
        result = CommandResult::kRefusedNotArmed;
      }
      break;
    case OperatorCommand::kDisarm:
      if (driving()) {
        enter_damping(Fault::kOperator);
        result = CommandResult::kAccepted;
      }
      break;
  }
  if (result != CommandResult::kAccepted && result != CommandResult::kNoChange) ++counts_.refused_commands;
  return result;
}

void SafetyController::enter_damping(Fault fault) {
  state_ = SafetyState::kDamping;
  fault_ = fault;
  active_armed_ = false;
  ++counts_.faults;
}

const JointCommand& SafetyController::tick(Time now) {
  // faults first, then the forward transitions, then the command for the state we end in
  if (driving() && !low_state_fresh(now)) enter_damping(Fault::kLowStateLost);
  if (state_ == SafetyState::kActive && !targets_fresh(now)) enter_damping(Fault::kTargetTimeout);
  if (state_ == SafetyState::kRamp && now - ramp_start_ >= config_.ramp_duration) state_ = SafetyState::kHold;
  if (state_ == SafetyState::kHold && active_armed_ && targets_fresh(now)) state_ = SafetyState::kActive;
  fill_command(now);
  return command_;
}

void SafetyController::fill_command(Time now) {
  auto& c = command_;
  switch (state_) {
    case SafetyState::kZeroTorque:
      for (std::size_t j = 0; j < kNumJoints; ++j) c.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
      c.kp.fill(0.0f);
      c.kd.fill(0.0f);
      break;
    case SafetyState::kRamp: {
      const double alpha = std::clamp(
          static_cast<double>((now - ramp_start_).count()) / static_cast<double>(config_.ramp_duration.count()), 0.0,
          1.0);
      for (std::size_t j = 0; j < kNumJoints; ++j) {
        const double from = ramp_from_q_[j];
        c.q[j] = soft_clamp(j, from + alpha * (g1::kJoints[j].default_rad - from));
        c.kp[j] = static_cast<float>(g1::kJoints[j].hold_kp);
        c.kd[j] = static_cast<float>(g1::kJoints[j].hold_kd);
      }
      break;
    }
    case SafetyState::kHold:
      for (std::size_t j = 0; j < kNumJoints; ++j) {
        c.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
        c.kp[j] = static_cast<float>(g1::kJoints[j].hold_kp);
        c.kd[j] = static_cast<float>(g1::kJoints[j].hold_kd);
      }
      break;
    case SafetyState::kActive:
      c = targets_;
      break;
    case SafetyState::kDamping:
      for (std::size_t j = 0; j < kNumJoints; ++j) c.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
      c.kp.fill(0.0f);
      c.kd.fill(static_cast<float>(config_.damping_kd));
      break;
  }
  // always-on last line: nothing non-finite leaves, whatever went wrong above
  bool ok = true;
  for (std::size_t j = 0; j < kNumJoints; ++j) ok = ok && finite(c.q[j]) && finite(c.kp[j]) && finite(c.kd[j]);
  if (!ok) {
    enter_damping(Fault::kBadOutput);
    for (std::size_t j = 0; j < kNumJoints; ++j) c.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
    c.kp.fill(0.0f);
    c.kd.fill(static_cast<float>(config_.damping_kd));
  }
}

}  // namespace scenebot::robot_service
