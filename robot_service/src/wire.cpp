#include "scenebot/robot_service/wire.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

#include "scenebot/core/config.hpp"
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

std::string where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

template <class T>
T scalar(const YAML::Node& node, const std::string& path, const std::string& field) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw config::ConfigError(where(path, node) + ": field '" + field + "': expected " +
                              (std::is_same_v<T, bool> ? "true or false" : "a number"));
  }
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
  if (!node.IsMap()) throw config::ConfigError(where(path, node) + ": field 'safety': expected a mapping");
  static const std::set<std::string> known{
      "control_period_ms", "watchdog_periods", "lowstate_timeout_ms", "ramp_s",
      "soft_limit_factor", "damping_kd",       "max_tilt_rad",        "joint_velocity_factor",
      "gain_limit_factor", "auto_active"};
  for (const auto& kv : node) {
    const auto key = config::yaml_key(kv.first, path, "safety");
    const std::string field = "safety." + key;
    if (!known.count(key)) throw config::ConfigError(where(path, kv.first) + ": unknown field '" + field + "'");
    const YAML::Node& v = kv.second;
    auto number = [&] {
      const double x = scalar<double>(v, path, field);
      if (!std::isfinite(x)) throw config::ConfigError(where(path, v) + ": field '" + field + "': not finite");
      return x;
    };
    if (key == "control_period_ms") {
      c.control_period = milliseconds(number());
    } else if (key == "watchdog_periods") {
      c.watchdog_periods = scalar<int>(v, path, field);
    } else if (key == "lowstate_timeout_ms") {
      c.lowstate_timeout = milliseconds(number());
    } else if (key == "ramp_s") {
      c.ramp_duration = milliseconds(number() * 1000.0);
    } else if (key == "soft_limit_factor") {
      c.soft_limit_factor = number();
    } else if (key == "damping_kd") {
      c.damping_kd = number();
    } else if (key == "max_tilt_rad") {
      c.max_tilt_rad = number();
    } else if (key == "joint_velocity_factor") {
      c.joint_velocity_factor = number();
    } else if (key == "gain_limit_factor") {
      c.gain_limit_factor = number();
    } else if (key == "auto_active") {
      c.auto_active = scalar<bool>(v, path, field);
    }
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      // validate() names the struct field; the message names the YAML key and where it is
      const std::string what = e.what();
      throw config::ConfigError(where(path, v) + ": field '" + field + "': " + what.substr(what.find(": ") + 2));
    }
  }
  return c;
}

}  // namespace scenebot::robot_service
