// SafetyController (robot_service/include/scenebot/robot_service/safety.hpp) in process, with explicit
// times: every transition of DESIGN.md's state machine, the watchdog to the nanosecond, clamping, and
// the rule that nothing non-finite ever leaves. Then the wire helpers (wire.hpp): LowCmd sealing,
// the operator words, the YAML `safety:` section.
#include <gtest/gtest.h>

#include <regex.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>

#include "scenebot/core/config.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/robot_service/safety.hpp"
#include "scenebot/robot_service/wire.hpp"

using namespace std::chrono_literals;
namespace g1 = scenebot::robot::g1;
namespace rs = scenebot::robot_service;
using rs::CommandResult;
using rs::Fault;
using rs::OperatorCommand;
using rs::SafetyConfig;
using rs::SafetyController;
using rs::SafetyState;
using rs::Time;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr Time kTick = 2ms;  // the service's 500 Hz

bool contains_regex(const std::string& text, const std::string& pattern) {
  regex_t re;
  if (regcomp(&re, pattern.c_str(), REG_EXTENDED | REG_NOSUB) != 0) {
    ADD_FAILURE() << "bad pattern " << pattern;
    return false;
  }
  const bool found = regexec(&re, text.c_str(), 0, nullptr, 0) == 0;
  regfree(&re);
  return found;
}

// A LowState at pose `q` (dq 0), pelvis tilted by `tilt_rad` about x.
unitree_hg::msg::LowState low_state(const std::array<double, 29>& q, double tilt_rad = 0) {
  unitree_hg::msg::LowState s{};
  s.mode_machine = g1::kModeMachine29Dof;
  for (std::size_t j = 0; j < 29; ++j) s.motor_state[j].q = static_cast<float>(q[j]);
  s.imu_state.quaternion = {static_cast<float>(std::cos(tilt_rad / 2)), static_cast<float>(std::sin(tilt_rad / 2)),
                            0.0f, 0.0f};
  return s;
}

std::array<double, 29> default_pose() {
  std::array<double, 29> q{};
  for (std::size_t j = 0; j < 29; ++j) q[j] = g1::kJoints[j].default_rad;
  return q;
}

// A pose away from the default: each joint a quarter of the way from the default to its upper limit.
std::array<double, 29> crouched_pose() {
  std::array<double, 29> q{};
  for (std::size_t j = 0; j < 29; ++j) {
    q[j] = g1::kJoints[j].default_rad + 0.25 * (g1::kJoints[j].upper_rad - g1::kJoints[j].default_rad);
  }
  return q;
}

// Policy targets at the default pose with gains distinct from the hold gains (so ACTIVE is visible).
scenebot::msg::JointTargets targets_at_default(std::uint64_t seq = 0) {
  scenebot::msg::JointTargets t;
  t.seq = seq;
  for (std::size_t j = 0; j < 29; ++j) {
    t.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
    t.kp[j] = static_cast<float>(g1::training_kp(j));
    t.kd[j] = static_cast<float>(g1::training_kd(j));
  }
  return t;
}

bool all_finite(const rs::JointCommand& c) {
  for (std::size_t j = 0; j < 29; ++j) {
    if (!std::isfinite(c.q[j]) || !std::isfinite(c.kp[j]) || !std::isfinite(c.kd[j])) return false;
  }
  return true;
}

bool is_damping(const rs::JointCommand& c) {
  for (std::size_t j = 0; j < 29; ++j) {
    if (c.kp[j] != 0.0f || c.kd[j] != 8.0f) return false;
  }
  return true;
}

bool is_hold_at(const rs::JointCommand& c, const std::array<double, 29>& q) {
  for (std::size_t j = 0; j < 29; ++j) {
    if (c.q[j] != static_cast<float>(q[j]) || c.kp[j] != static_cast<float>(g1::kJoints[j].hold_kp) ||
        c.kd[j] != static_cast<float>(g1::kJoints[j].hold_kd)) {
      return false;
    }
  }
  return true;
}

// Drives a controller through simulated time: a LowState at every 2 ms tick (unless paused), policy
// targets every 20 ms (when on), one tick() per 2 ms.
class Rig {
 public:
  explicit Rig(SafetyConfig config = {}) : c(config) {}
  SafetyController c;
  Time now{0};
  std::array<double, 29> pose = default_pose();
  bool send_low_state = true;
  bool send_targets = false;
  Time next_target{0};
  std::uint64_t seq = 0;
  Time last_target{-1};

  // Advances to `until` (exclusive of the end instant), calling `each` after every tick.
  void run_for(Time duration, const std::function<void(const rs::JointCommand&)>& each = {}) {
    const Time until = now + duration;
    while (now < until) step(each);
  }
  void step(const std::function<void(const rs::JointCommand&)>& each = {}) {
    if (send_low_state) c.on_low_state(low_state(pose), now);
    if (send_targets && now >= next_target) {
      c.on_targets(targets_at_default(++seq), now);
      last_target = now;
      next_target = now + 20ms;
    }
    const auto& cmd = c.tick(now);
    if (each) each(cmd);
    now += kTick;
  }
  // Armed, ramped and ACTIVE on default-pose targets (auto-active must be set).
  void go_active() {
    c.on_low_state(low_state(pose), now);
    ASSERT_EQ(c.on_operator(OperatorCommand::kArm, now), CommandResult::kAccepted);
    send_targets = true;
    run_for(2s + kTick);
    ASSERT_EQ(c.state(), SafetyState::kActive);
  }
};

SafetyConfig auto_active() {
  SafetyConfig c;
  c.auto_active = true;
  return c;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// construction: every bad field is refused, naming it
// ------------------------------------------------------------------------------------------------

TEST(SafetyConfig, EveryBadFieldIsRefusedByName) {
  struct Case {
    std::function<void(SafetyConfig&)> spoil;
    std::string field;
  };
  const Case cases[] = {
      {[](SafetyConfig& c) { c.control_period = 0ms; }, "control_period"},
      {[](SafetyConfig& c) { c.watchdog_periods = 0; }, "watchdog_periods"},
      {[](SafetyConfig& c) { c.lowstate_timeout = -1ms; }, "lowstate_timeout"},
      {[](SafetyConfig& c) { c.ramp_duration = 0s; }, "ramp_duration"},
      {[](SafetyConfig& c) { c.soft_limit_factor = 1.01; }, "soft_limit_factor"},
      {[](SafetyConfig& c) { c.soft_limit_factor = std::nan(""); }, "soft_limit_factor"},
      {[](SafetyConfig& c) { c.damping_kd = -1; }, "damping_kd"},
      {[](SafetyConfig& c) { c.max_tilt_rad = 0; }, "max_tilt_rad"},
      {[](SafetyConfig& c) { c.joint_velocity_factor = 0; }, "joint_velocity_factor"},
      {[](SafetyConfig& c) { c.gain_limit_factor = 0.5; }, "gain_limit_factor"},
  };
  for (const auto& k : cases) {
    SafetyConfig c;
    k.spoil(c);
    try {
      SafetyController controller(c);
      ADD_FAILURE() << "accepted a bad " << k.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_TRUE(contains_regex(e.what(), "^safety\\." + k.field + ": ")) << e.what();
    }
  }
  // a soft range so narrow that the default pose falls outside it cannot be held
  SafetyConfig narrow;
  narrow.soft_limit_factor = 0.05;
  EXPECT_THROW(SafetyController{narrow}, std::invalid_argument);
  EXPECT_NO_THROW(SafetyController{SafetyConfig{}});
}

// ------------------------------------------------------------------------------------------------
// the state machine
// ------------------------------------------------------------------------------------------------

// The start: limp (kp 0, kd 0), and it stays limp whatever targets arrive.
TEST(SafetyController, StartsInZeroTorqueAndIgnoresTargets) {
  Rig rig(auto_active());
  rig.send_targets = true;
  rig.run_for(1s, [](const rs::JointCommand& c) {
    for (std::size_t j = 0; j < 29; ++j) {
      ASSERT_EQ(c.kp[j], 0.0f);
      ASSERT_EQ(c.kd[j], 0.0f);
    }
  });
  EXPECT_EQ(rig.c.state(), SafetyState::kZeroTorque);
  EXPECT_EQ(rig.c.counts().targets, 50u);
}

// Arming needs a LowState younger than the timeout: the ramp starts from the measured pose.
TEST(SafetyController, ArmNeedsFreshLowState) {
  SafetyController c;
  EXPECT_EQ(c.on_operator(OperatorCommand::kArm, Time{0}), CommandResult::kRefusedNoLowState);
  c.on_low_state(low_state(default_pose()), Time{0});
  EXPECT_EQ(c.on_operator(OperatorCommand::kArm, 60ms), CommandResult::kRefusedNoLowState);  // 60 ms old
  EXPECT_EQ(c.state(), SafetyState::kZeroTorque);
  EXPECT_EQ(c.on_operator(OperatorCommand::kArm, 60ms - Time{1}), CommandResult::kAccepted);
  EXPECT_EQ(c.state(), SafetyState::kRamp);
  EXPECT_EQ(c.on_operator(OperatorCommand::kArm, 60ms), CommandResult::kNoChange);
  EXPECT_EQ(c.counts().refused_commands, 2u);
}

// The ramp is linear from the measured pose to the default pose over exactly 2 s, with hold gains; at
// 2 s it is HOLD at the default pose.
TEST(SafetyController, RampReachesDefaultPoseInTwoSeconds) {
  Rig rig;
  rig.pose = crouched_pose();
  const auto from = crouched_pose();
  const auto to = default_pose();
  rig.c.on_low_state(low_state(rig.pose), rig.now);
  ASSERT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
  double worst = 0;
  rig.run_for(2s, [&](const rs::JointCommand& c) {
    ASSERT_EQ(rig.c.state(), SafetyState::kRamp) << "at " << rig.now.count() << " ns";
    const double alpha = std::chrono::duration<double>(rig.now).count() / 2.0;
    for (std::size_t j = 0; j < 29; ++j) {
      const double expected = from[j] + alpha * (to[j] - from[j]);
      worst = std::max(worst, std::fabs(c.q[j] - expected));
      ASSERT_EQ(c.kp[j], static_cast<float>(g1::kJoints[j].hold_kp));
      ASSERT_EQ(c.kd[j], static_cast<float>(g1::kJoints[j].hold_kd));
    }
  });
  EXPECT_LT(worst, 1e-6);  // float rounding of the interpolated angle
  ASSERT_EQ(rig.now, 2s);
  const auto& at_2s = rig.c.tick(rig.now);
  EXPECT_EQ(rig.c.state(), SafetyState::kHold);
  EXPECT_TRUE(is_hold_at(at_2s, to));
  // the mid-point, exactly
  Rig half;
  half.pose = crouched_pose();
  half.c.on_low_state(low_state(half.pose), Time{0});
  half.c.on_operator(OperatorCommand::kArm, Time{0});
  half.c.on_low_state(low_state(half.pose), 1s);
  const auto& mid = half.c.tick(1s);
  for (std::size_t j = 0; j < 29; ++j) EXPECT_NEAR(mid.q[j], 0.5 * (from[j] + to[j]), 1e-6) << "joint " << j;
}

// HOLD -> ACTIVE needs both fresh targets and the operator's "active"; only ACTIVE forwards targets.
TEST(SafetyController, ActiveNeedsOperatorAndFreshTargets) {
  Rig rig;
  rig.c.on_low_state(low_state(rig.pose), rig.now);
  ASSERT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
  rig.send_targets = true;
  rig.run_for(3s);
  EXPECT_EQ(rig.c.state(), SafetyState::kHold) << "went ACTIVE without the operator";
  EXPECT_TRUE(is_hold_at(rig.c.command(), default_pose()));
  rig.send_targets = false;
  rig.run_for(100ms);  // targets go stale
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kActive, rig.now), CommandResult::kAccepted);
  rig.run_for(100ms);
  EXPECT_EQ(rig.c.state(), SafetyState::kHold) << "went ACTIVE on stale targets";
  rig.send_targets = true;
  rig.next_target = rig.now;
  rig.step();
  ASSERT_EQ(rig.c.state(), SafetyState::kActive);
  const auto t = targets_at_default();
  for (std::size_t j = 0; j < 29; ++j) {
    EXPECT_EQ(rig.c.command().kp[j], t.kp[j]);
    EXPECT_EQ(rig.c.command().kd[j], t.kd[j]);
  }
  // "active" before arming is refused
  SafetyController limp;
  EXPECT_EQ(limp.on_operator(OperatorCommand::kActive, Time{0}), CommandResult::kRefusedNotArmed);
}

// The watchdog: targets every 20 ms never trip it; after the last one, ACTIVE lasts exactly three
// control periods (60 ms) and the tick at 60 ms is DAMPING (kp 0, kd 8).
TEST(SafetyController, WatchdogFiresAfterExactlyThreeMissedPeriods) {
  Rig rig(auto_active());
  rig.go_active();
  rig.run_for(5s, [&](const rs::JointCommand&) { ASSERT_EQ(rig.c.state(), SafetyState::kActive); });
  rig.send_targets = false;
  const Time last = rig.last_target;
  ASSERT_GT(last, Time{0});
  // tick at every nanosecond boundary that matters: just before and at 60 ms
  rig.c.on_low_state(low_state(rig.pose), last + 59ms);
  rig.c.tick(last + 60ms - Time{1});
  EXPECT_EQ(rig.c.state(), SafetyState::kActive);
  const auto& cmd = rig.c.tick(last + 60ms);
  EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
  EXPECT_EQ(rig.c.fault(), Fault::kTargetTimeout);
  EXPECT_TRUE(is_damping(cmd));
  // a longer control period stretches the watchdog with it
  SafetyConfig slow = auto_active();
  slow.control_period = 40ms;
  EXPECT_EQ(slow.watchdog_timeout(), 120ms);
}

// A NaN (or infinite) q, kp or kd in ACTIVE: DAMPING at once, and no command ever holds a non-finite value.
TEST(SafetyController, NonFiniteTargetDampsAndNeverReachesTheOutput) {
  for (float bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 3; ++field) {
      for (std::size_t joint : {std::size_t{0}, std::size_t{3}, std::size_t{28}}) {
        SCOPED_TRACE("value " + std::to_string(bad) + ", field " + std::to_string(field) + ", joint " +
                     std::to_string(joint));
        Rig rig(auto_active());
        rig.go_active();
        auto t = targets_at_default(1000);
        (field == 0 ? t.q : field == 1 ? t.kp : t.kd)[joint] = bad;
        rig.c.on_targets(t, rig.now);
        EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
        EXPECT_EQ(rig.c.fault(), Fault::kNonFiniteTarget);
        EXPECT_EQ(rig.c.counts().non_finite_targets, 1u);
        const auto& cmd = rig.c.tick(rig.now);
        EXPECT_TRUE(all_finite(cmd));
        EXPECT_TRUE(is_damping(cmd));
        // and they keep coming: still damping, still finite
        for (int k = 0; k < 10; ++k) {
          rig.c.on_targets(t, rig.now);
          rig.step();
          ASSERT_TRUE(all_finite(rig.c.command()));
          ASSERT_TRUE(is_damping(rig.c.command()));
        }
      }
    }
  }
}

// Outside ACTIVE a non-finite target is dropped and does not count as fresh: HOLD never goes ACTIVE on it.
TEST(SafetyController, NonFiniteTargetInHoldIsDroppedNotFresh) {
  Rig rig(auto_active());
  rig.c.on_low_state(low_state(rig.pose), rig.now);
  rig.c.on_operator(OperatorCommand::kArm, rig.now);
  rig.run_for(2s + kTick);
  ASSERT_EQ(rig.c.state(), SafetyState::kHold);
  auto t = targets_at_default();
  t.q[7] = kNaN;
  for (int k = 0; k < 50; ++k) {
    rig.c.on_targets(t, rig.now);
    rig.step();
    ASSERT_EQ(rig.c.state(), SafetyState::kHold);
    ASSERT_TRUE(all_finite(rig.c.command()));
  }
  EXPECT_EQ(rig.c.counts().non_finite_targets, 50u);
}

// Targets beyond the ranges come out at the soft limits (95 % of each range about its middle); gains are
// clamped to [0, 2 x max(hold, training)].
TEST(SafetyController, TargetsAreClampedToSoftLimitsAndGainLimits) {
  Rig rig(auto_active());
  rig.go_active();
  for (int side : {+1, -1}) {
    auto t = targets_at_default();
    for (std::size_t j = 0; j < 29; ++j) {
      t.q[j] = static_cast<float>(side > 0 ? g1::kJoints[j].upper_rad + 1.0 : g1::kJoints[j].lower_rad - 1.0);
      t.kp[j] = side > 0 ? 1e6f : -5.0f;
      t.kd[j] = side > 0 ? 1e6f : -1.0f;
    }
    rig.c.on_targets(t, rig.now);
    const auto& cmd = rig.c.tick(rig.now);
    ASSERT_EQ(rig.c.state(), SafetyState::kActive);
    for (std::size_t j = 0; j < 29; ++j) {
      const auto& s = g1::kJoints[j];
      const double mid = 0.5 * (s.lower_rad + s.upper_rad), half = 0.5 * (s.upper_rad - s.lower_rad);
      EXPECT_NEAR(cmd.q[j], mid + side * 0.95 * half, 1e-6) << s.name;
      EXPECT_GT(std::fabs(cmd.q[j] - (side > 0 ? s.upper_rad : s.lower_rad)), 0.04 * half) << s.name;
      const double kp_max = 2 * std::max(s.hold_kp, g1::training_kp(j));
      const double kd_max = 2 * std::max(s.hold_kd, g1::training_kd(j));
      EXPECT_NEAR(cmd.kp[j], side > 0 ? kp_max : 0.0, 1e-3) << s.name;
      EXPECT_NEAR(cmd.kd[j], side > 0 ? kd_max : 0.0, 1e-4) << s.name;
    }
  }
  // one number by hand: the knee, [-0.087267, 2.8798] -> upper 1.396267 + 0.95 * 1.483533 = 2.805623
  EXPECT_NEAR(rig.c.soft_upper(3), 2.805623, 1e-6);
  EXPECT_EQ(rig.c.counts().clamped_q, 2u);
  EXPECT_EQ(rig.c.counts().clamped_gains, 2u);
  // a target inside the soft range passes unchanged
  auto inside = targets_at_default();
  inside.q[18] = 1.0f;
  rig.c.on_targets(inside, rig.now);
  EXPECT_EQ(rig.c.tick(rig.now).q[18], 1.0f);
}

// E-stop: DAMPING from any state, latched; arm is refused until it is cleared, and clearing does not
// re-arm by itself.
TEST(SafetyController, EStopDampsFromEveryStateAndReArmNeedsClearAndOperator) {
  for (SafetyState from : {SafetyState::kZeroTorque, SafetyState::kRamp, SafetyState::kHold, SafetyState::kActive}) {
    SCOPED_TRACE(std::string(rs::to_string(from)));
    Rig rig(auto_active());
    rig.send_targets = from != SafetyState::kHold;  // without targets, auto-active stays in HOLD
    if (from != SafetyState::kZeroTorque) {
      rig.c.on_low_state(low_state(rig.pose), rig.now);
      rig.c.on_operator(OperatorCommand::kArm, rig.now);
      rig.run_for(from == SafetyState::kRamp ? 1s : 2s + 10 * kTick);
    } else {
      rig.run_for(100ms);
    }
    ASSERT_EQ(rig.c.state(), from);
    rig.c.on_estop(true, rig.now);
    EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
    EXPECT_EQ(rig.c.fault(), Fault::kEStop);
    rig.run_for(100ms, [](const rs::JointCommand& c) { ASSERT_TRUE(is_damping(c)); });
    EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kRefusedEStop);
    rig.c.on_estop(false, rig.now);
    rig.run_for(100ms);
    EXPECT_EQ(rig.c.state(), SafetyState::kDamping) << "clearing the e-stop re-armed by itself";
    EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
    EXPECT_EQ(rig.c.state(), SafetyState::kRamp);
  }
}

// After a watchdog trip, resumed targets do not bring ACTIVE back: only an operator arm does (through RAMP).
TEST(SafetyController, ReArmFromDampingRequiresTheOperator) {
  Rig rig(auto_active());
  rig.go_active();
  rig.send_targets = false;
  rig.run_for(100ms);
  ASSERT_EQ(rig.c.state(), SafetyState::kDamping);
  rig.send_targets = true;
  rig.next_target = rig.now;
  rig.run_for(3s, [&](const rs::JointCommand& c) {
    ASSERT_EQ(rig.c.state(), SafetyState::kDamping);
    ASSERT_TRUE(is_damping(c));
  });
  EXPECT_FALSE(rig.c.active_armed());
  ASSERT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
  EXPECT_EQ(rig.c.state(), SafetyState::kRamp);
  rig.run_for(2s + kTick);
  EXPECT_EQ(rig.c.state(), SafetyState::kActive);
  EXPECT_EQ(rig.c.counts().faults, 1u);
}

// No LowState for 60 ms while driving: DAMPING; arm is refused until LowStates come back. In
// ZERO_TORQUE a silent robot is no fault.
TEST(SafetyController, LostLowStateDampsAndBlocksArm) {
  Rig rig(auto_active());
  rig.go_active();
  const Time last = rig.now - kTick;  // the last LowState went with the last step
  rig.send_low_state = false;
  rig.c.on_targets(targets_at_default(), last + 50ms);
  rig.c.tick(last + 60ms - Time{1});
  EXPECT_EQ(rig.c.state(), SafetyState::kActive);
  rig.c.tick(last + 60ms);
  EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
  EXPECT_EQ(rig.c.fault(), Fault::kLowStateLost);
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, last + 100ms), CommandResult::kRefusedNoLowState);
  rig.c.on_low_state(low_state(rig.pose), last + 200ms);
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, last + 200ms), CommandResult::kAccepted);

  Rig limp;
  limp.send_low_state = false;
  limp.run_for(1s);
  EXPECT_EQ(limp.c.state(), SafetyState::kZeroTorque);
}

// Termination predicates: pelvis tilt beyond 1.0 rad, or a joint faster than its velocity limit, while
// driving -> DAMPING; arming is refused while the last LowState fails them.
TEST(SafetyController, TiltAndJointVelocityPredicatesDamp) {
  {
    Rig rig(auto_active());
    rig.go_active();
    rig.c.on_low_state(low_state(rig.pose, 0.95), rig.now);
    EXPECT_EQ(rig.c.state(), SafetyState::kActive) << "0.95 rad is inside the 1.0 rad bound";
    EXPECT_NEAR(rig.c.tilt_rad(), 0.95, 1e-6);
    rig.c.on_low_state(low_state(rig.pose, 1.05), rig.now);
    EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
    EXPECT_EQ(rig.c.fault(), Fault::kTilt);
    EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kRefusedPredicate);
    rig.c.on_low_state(low_state(rig.pose, 0.0), rig.now);
    EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
  }
  {
    Rig rig(auto_active());
    rig.go_active();
    auto s = low_state(rig.pose);
    s.motor_state[18].dq = static_cast<float>(g1::kJoints[18].velocity_rad_s * 0.99);
    rig.c.on_low_state(s, rig.now);
    EXPECT_EQ(rig.c.state(), SafetyState::kActive);
    s.motor_state[18].dq = static_cast<float>(-g1::kJoints[18].velocity_rad_s * 1.01);
    rig.c.on_low_state(s, rig.now);
    EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
    EXPECT_EQ(rig.c.fault(), Fault::kJointVelocity);
  }
  {  // a robot lying on its side cannot be armed
    SafetyController c;
    c.on_low_state(low_state(default_pose(), 1.5), Time{0});
    EXPECT_EQ(c.on_operator(OperatorCommand::kArm, Time{0}), CommandResult::kRefusedPredicate);
    EXPECT_EQ(c.state(), SafetyState::kZeroTorque);
  }
}

// A LowState with a NaN joint angle or a zero quaternion is dropped; while driving it is a fault.
TEST(SafetyController, NonFiniteLowStateIsDroppedAndDamps) {
  Rig rig(auto_active());
  rig.go_active();
  auto bad = low_state(rig.pose);
  bad.motor_state[4].q = kNaN;
  EXPECT_FALSE(rig.c.on_low_state(bad, rig.now));
  EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
  EXPECT_EQ(rig.c.fault(), Fault::kBadLowState);
  EXPECT_TRUE(all_finite(rig.c.tick(rig.now)));
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kRefusedPredicate);
  auto zero_quat = low_state(rig.pose);
  zero_quat.imu_state.quaternion = {0, 0, 0, 0};
  EXPECT_FALSE(rig.c.on_low_state(zero_quat, rig.now));
  EXPECT_EQ(rig.c.counts().bad_low_states, 2u);
  EXPECT_TRUE(rig.c.on_low_state(low_state(rig.pose), rig.now));
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kArm, rig.now), CommandResult::kAccepted);
}

// The operator's disarm: DAMPING (an operator's, so the heartbeat says inactive, not error).
TEST(SafetyController, DisarmDampsAndIsNoError) {
  Rig rig(auto_active());
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kDisarm, rig.now), CommandResult::kNoChange);
  rig.go_active();
  EXPECT_EQ(rig.c.on_operator(OperatorCommand::kDisarm, rig.now), CommandResult::kAccepted);
  EXPECT_EQ(rig.c.state(), SafetyState::kDamping);
  EXPECT_EQ(rig.c.fault(), Fault::kOperator);
  EXPECT_EQ(rs::health_state(rig.c.state(), rig.c.fault()), 1);
  EXPECT_EQ(rs::health_state(SafetyState::kDamping, Fault::kTargetTimeout), 3);
  EXPECT_EQ(rs::health_state(SafetyState::kActive, Fault::kNone), 2);
}

// A whole session with random faults thrown in: whatever happens, every command is finite, inside the
// soft ranges and the gain limits, and DAMPING is exactly kp 0 / kd 8.
TEST(SafetyController, EveryCommandIsFiniteAndInsideTheLimits) {
  Rig rig(auto_active());
  rig.send_targets = true;
  unsigned seed = 12345;
  auto next = [&] { return (seed = seed * 1103515245u + 12345u) >> 16; };
  std::size_t states_seen[5] = {};
  for (int k = 0; k < 50000; ++k) {  // 100 s
    const unsigned r = next() % 1000;
    if (r == 0) rig.c.on_estop(true, rig.now);
    if (r == 1) rig.c.on_estop(false, rig.now);
    if (r < 20) rig.c.on_operator(OperatorCommand::kArm, rig.now);
    if (r == 2) {
      auto t = targets_at_default();
      t.q[next() % 29] = kNaN;
      rig.c.on_targets(t, rig.now);
    }
    if (r == 3) rig.send_targets = !rig.send_targets;
    if (r == 4) rig.pose[next() % 29] += 5.0;  // far outside the range
    if (r == 5) rig.pose = default_pose();
    rig.step([&](const rs::JointCommand& c) {
      ++states_seen[static_cast<int>(rig.c.state())];
      ASSERT_TRUE(all_finite(c));
      for (std::size_t j = 0; j < 29; ++j) {
        ASSERT_GE(c.q[j], rig.c.soft_lower(j) - 1e-6);
        ASSERT_LE(c.q[j], rig.c.soft_upper(j) + 1e-6);
        ASSERT_GE(c.kp[j], 0.0f);
        ASSERT_LE(c.kp[j], rig.c.kp_limit(j) + 1e-3);
        ASSERT_GE(c.kd[j], 0.0f);
      }
      if (rig.c.state() == SafetyState::kDamping) {
        ASSERT_TRUE(is_damping(c));
      }
    });
  }
  for (int s = 0; s < 5; ++s) EXPECT_GT(states_seen[s], 0u) << "never in " << rs::to_string(SafetyState(s));
}

// ------------------------------------------------------------------------------------------------
// wire helpers
// ------------------------------------------------------------------------------------------------

TEST(RobotWire, LowCmdIsSealedEchoesModeMachineAndDisablesSpareMotors) {
  SafetyController c;
  auto cmd = rs::make_low_cmd(c.command(), 5);
  EXPECT_TRUE(scenebot::robot::crc_ok(cmd));
  EXPECT_EQ(cmd.mode_machine, 5);
  EXPECT_EQ(cmd.mode_pr, 0);
  for (std::size_t m = 0; m < 29; ++m) EXPECT_EQ(cmd.motor_cmd[m].mode, 1);
  for (std::size_t m = 29; m < 35; ++m) {
    EXPECT_EQ(cmd.motor_cmd[m].mode, 0);
    EXPECT_EQ(cmd.motor_cmd[m].kp, 0.0f);
  }
  cmd.motor_cmd[3].q += 0.1f;
  EXPECT_FALSE(scenebot::robot::crc_ok(cmd));
  EXPECT_EQ(rs::make_low_cmd(c.command(), 7).mode_machine, 7);
}

TEST(RobotWire, LowStateWithBadCrcIsRefused) {
  auto s = low_state(default_pose());
  scenebot::robot::seal(s);
  EXPECT_EQ(rs::check_low_state(s), rs::LowStateVerdict::kOk);
  s.tick += 1;
  EXPECT_EQ(rs::check_low_state(s), rs::LowStateVerdict::kBadCrc);
}

TEST(RobotWire, JointStateAndImuCarryTheLowState) {
  auto s = low_state(crouched_pose(), 0.3);
  s.motor_state[5].dq = 1.5f;
  s.motor_state[6].tau_est = -2.0f;
  s.imu_state.gyroscope = {0.1f, 0.2f, 0.3f};
  const auto js = rs::joint_state_from(s, 123, 7);
  EXPECT_EQ(js.stamp_ns, 123u);
  EXPECT_EQ(js.seq, 7u);
  for (std::size_t j = 0; j < 29; ++j) EXPECT_EQ(js.q[j], s.motor_state[j].q);
  EXPECT_EQ(js.dq[5], 1.5f);
  EXPECT_EQ(js.tau[6], -2.0f);
  const auto without_torso = rs::imu_from(s, std::nullopt, 5);
  EXPECT_EQ(without_torso.pelvis.quat_wxyz, s.imu_state.quaternion);
  EXPECT_EQ(without_torso.pelvis.gyro_rad_s, s.imu_state.gyroscope);
  EXPECT_EQ(without_torso.torso.quat_wxyz[0], 0.0f);
  unitree_hg::msg::IMUState torso{};
  torso.quaternion = {1, 0, 0, 0};
  torso.accelerometer = {0, 0, 9.81f};
  const auto with_torso = rs::imu_from(s, torso, 5);
  EXPECT_EQ(with_torso.torso.quat_wxyz[0], 1.0f);
  EXPECT_EQ(with_torso.torso.accel_m_s2[2], 9.81f);
}

TEST(RobotWire, OperatorWordsRoundTripAndOthersAreRefused) {
  for (auto c : {OperatorCommand::kArm, OperatorCommand::kActive, OperatorCommand::kDisarm}) {
    EXPECT_EQ(rs::parse_operator_command(rs::make_operator_command(c, "test", 1)), c);
  }
  scenebot::msg::EStop s;
  for (const char* word : {"", "ARM", "arm ", "go"}) {
    s.reason = word;
    EXPECT_FALSE(rs::parse_operator_command(s).has_value()) << "'" << word << "'";
  }
}

namespace {
std::string write_temp(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("scenebot_safety_test_" + std::to_string(::getpid()) + "_" +
                     ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}
}  // namespace

TEST(RobotWire, SafetyYamlReadsEveryKeyAndNamesBadOnes) {
  const std::string good = write_temp(
      "safety:\n  control_period_ms: 10\n  watchdog_periods: 4\n  lowstate_timeout_ms: 30\n  ramp_s: 3.5\n"
      "  soft_limit_factor: 0.9\n  damping_kd: 5\n  max_tilt_rad: 0.7\n  joint_velocity_factor: 1.5\n"
      "  gain_limit_factor: 3\n  auto_active: true\n");
  const auto c = rs::safety_from_yaml(scenebot::config::load_yaml_file(good)["safety"], good);
  EXPECT_EQ(c.watchdog_timeout(), 40ms);
  EXPECT_EQ(c.lowstate_timeout, 30ms);
  EXPECT_EQ(c.ramp_duration, 3500ms);
  EXPECT_EQ(c.soft_limit_factor, 0.9);
  EXPECT_EQ(c.damping_kd, 5.0);
  EXPECT_EQ(c.max_tilt_rad, 0.7);
  EXPECT_EQ(c.joint_velocity_factor, 1.5);
  EXPECT_EQ(c.gain_limit_factor, 3.0);
  EXPECT_TRUE(c.auto_active);
  std::filesystem::remove(good);

  struct Case {
    std::string yaml, pattern;
  };
  const Case cases[] = {
      {"safety:\n  ramp_s: 2\n  watchdog: 3\n", ":3: unknown field 'safety.watchdog'"},
      {"safety:\n  damping_kd: -1\n", ":2: field 'safety.damping_kd': must be in"},
      {"safety:\n  max_tilt_rad: fast\n", ":2: field 'safety.max_tilt_rad': expected a number"},
      {"safety:\n  auto_active: 3\n", ":2: field 'safety.auto_active': expected true or false"},
      {"safety:\n  control_period_ms: .nan\n", ":2: field 'safety.control_period_ms': not a finite number"},
      {"safety:\n  ramp_s: 0\n", ":2: field 'safety.ramp_s': must be positive"},
      {"safety: [1, 2]\n", ":1: field 'safety': expected a mapping"},
  };
  for (const auto& k : cases) {
    const std::string path = write_temp(k.yaml);
    try {
      rs::safety_from_yaml(scenebot::config::load_yaml_file(path)["safety"], path);
      ADD_FAILURE() << "accepted " << k.yaml;
    } catch (const scenebot::config::ConfigError& e) {
      EXPECT_TRUE(contains_regex(e.what(), k.pattern)) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
    }
    std::filesystem::remove(path);
  }
}
