#include "scenebot/robot_service/wire.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "scenebot/core/yaml_fields.hpp"
#include "scenebot/robot/crc.hpp"

namespace scenebot::robot_service {
namespace {

scenebot::msg::ImuSample sample_from(const unitree_hg::msg::IMUState& imu) {
  scenebot::msg::ImuSample s;
  s.quat_wxyz = imu.quaternion;
  s.gyro_rad_s = imu.gyroscope;
  s.accel_m_s2 = imu.accelerometer;
  return s;
}

Time milliseconds(double ms) { return Time(static_cast<Time::rep>(std::llround(ms * 1e6))); }

}  // namespace

LowStateVerdict check_low_state(const unitree_hg::msg::LowState& state) {
  return robot::crc_ok(state) ? LowStateVerdict::kOk : LowStateVerdict::kBadCrc;
}

unitree_hg::msg::LowCmd make_low_cmd(const JointCommand& command, std::uint8_t mode_machine) {
  unitree_hg::msg::LowCmd cmd{};
  cmd.mode_pr = 0;
  cmd.mode_machine = mode_machine;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    auto& m = cmd.motor_cmd[j];
    m.mode = 1;
    m.q = command.q[j];
    m.dq = 0.0f;
    m.tau = 0.0f;
    m.kp = command.kp[j];
    m.kd = command.kd[j];
  }
  robot::seal(cmd);
  return cmd;
}

scenebot::msg::JointState joint_state_from(const unitree_hg::msg::LowState& state, std::uint64_t stamp_ns,
                                           std::uint64_t seq) {
  scenebot::msg::JointState js;
  js.stamp_ns = stamp_ns;
  js.seq = seq;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    js.q[j] = state.motor_state[j].q;
    js.dq[j] = state.motor_state[j].dq;
    js.tau[j] = state.motor_state[j].tau_est;
  }
  return js;
}

scenebot::msg::Imu imu_from(const unitree_hg::msg::LowState& state,
                            const std::optional<unitree_hg::msg::IMUState>& torso, std::uint64_t stamp_ns) {
  scenebot::msg::Imu imu;
  imu.stamp_ns = stamp_ns;
  imu.pelvis = sample_from(state.imu_state);
  if (torso) imu.torso = sample_from(*torso);
  return imu;
}

std::optional<OperatorCommand> parse_operator_command(const scenebot::msg::EStop& sample) {
  for (OperatorCommand c : {OperatorCommand::kArm, OperatorCommand::kActive, OperatorCommand::kDisarm}) {
    if (sample.reason == to_string(c)) return c;
  }
  return std::nullopt;
}

scenebot::msg::EStop make_operator_command(OperatorCommand command, const std::string& source, std::uint64_t stamp_ns) {
  scenebot::msg::EStop s;
  s.stamp_ns = stamp_ns;
  s.source = source;
  s.engage = true;
  s.reason = std::string(to_string(command));
  return s;
}

std::uint8_t health_state(SafetyState state, Fault fault) {
  switch (state) {
    case SafetyState::kActive:
      return 2;
    case SafetyState::kDamping:
      return fault == Fault::kOperator ? 1 : 3;
    default:
      return 1;
  }
}

SafetyConfig safety_from_yaml(const YAML::Node& node, const std::string& path, SafetyConfig c) {
  if (!node || node.IsNull()) return c;
  config::Fields f(node, path, "safety");
  const auto ms = [](Time t) { return std::chrono::duration<double, std::milli>(t).count(); };
  double control_period_ms = ms(c.control_period), lowstate_timeout_ms = ms(c.lowstate_timeout),
         ramp_s = ms(c.ramp_duration) / 1000.0;
  f.get("control_period_ms", control_period_ms)
      .get("watchdog_periods", c.watchdog_periods)
      .get("lowstate_timeout_ms", lowstate_timeout_ms)
      .get("ramp_s", ramp_s)
      .get("soft_limit_factor", c.soft_limit_factor)
      .get("damping_kd", c.damping_kd)
      .get("max_tilt_rad", c.max_tilt_rad)
      .get("joint_velocity_factor", c.joint_velocity_factor)
      .get("gain_limit_factor", c.gain_limit_factor)
      .get("auto_active", c.auto_active)
      .finish();
  c.control_period = milliseconds(control_period_ms);
  c.lowstate_timeout = milliseconds(lowstate_timeout_ms);
  c.ramp_duration = milliseconds(ramp_s * 1000.0);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    // validate() says "safety.<struct field>: why"; the error names the YAML key and its line
    const std::string what = e.what();
    const std::size_t colon = what.find(": ");
    std::string key = what.substr(std::string("safety.").size(), colon - std::string("safety.").size());
    if (key == "control_period" || key == "lowstate_timeout") key += "_ms";
    if (key == "ramp_duration") key = "ramp_s";
    const YAML::Node v = node[key];
    throw config::ConfigError(f.where(v ? v : node) + ": field 'safety." + key + "': " + what.substr(colon + 2));
  }
  return c;
}

}  // namespace scenebot::robot_service
