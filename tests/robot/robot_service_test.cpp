// scenebot-robot between scenebot-sim and this test, three processes over loopback DDS: the bridge
// arms, ramps and holds, forwards this test's 50 Hz targets in ACTIVE, damps within the watchdog's
// 60 ms when they stop, stays damped until the operator re-arms, damps on a NaN target, and never puts
// a non-finite value or a bad CRC on rt/lowcmd. Reads SCENEBOT_TEST_DOMAIN and, optionally,
// SCENEBOT_TEST_SIM_DDS / SCENEBOT_TEST_ROBOT_DDS / SCENEBOT_TEST_PEER_DDS (default cyclonedds).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "../support/process.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

using namespace std::chrono_literals;
namespace g1 = scenebot::robot::g1;
namespace st = scenebot::transport;
namespace rs = scenebot::robot_service;
using scenebot::testing::Process;
using Clock = std::chrono::steady_clock;
using unitree_hg::msg::LowCmd;

namespace {

// The functional bound: damping within 3 control periods of the last target. The slack covers what
// the watchdog cannot: one 2 ms command tick, loopback delivery and scheduling on a loaded 2-core CI
// machine (docs/ROBOT_SERVICE.md). Measured on this machine: see the test's printout.
constexpr auto kWatchdog = 60ms;
constexpr auto kLatencySlack = 20ms;

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 79;
}
std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : fallback;
}
std::string exe(const char* name) { return scenebot::testing::bin_dir() + "/../" + name; }

// The test's targets: the default pose with 1.25 x the hold gains, so ACTIVE shows on rt/lowcmd.
float active_kp(std::size_t j) { return static_cast<float>(1.25 * g1::kJoints[j].hold_kp); }
scenebot::msg::JointTargets default_targets() {
  scenebot::msg::JointTargets t;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    t.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
    t.kp[j] = active_kp(j);
    t.kd[j] = static_cast<float>(g1::kJoints[j].hold_kd);
  }
  return t;
}

enum class Kind { kZeroTorque, kHold, kActive, kDamping, kOther };
const char* name(Kind k) {
  switch (k) {
    case Kind::kZeroTorque:
      return "zero torque";
    case Kind::kHold:
      return "hold gains";
    case Kind::kActive:
      return "active";
    case Kind::kDamping:
      return "damping";
    case Kind::kOther:
      return "other";
  }
  return "?";
}
Kind classify(const LowCmd& c) {
  bool zero = true, damping = true, hold = true, active = true;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    const auto& m = c.motor_cmd[j];
    zero = zero && m.kp == 0.0f && m.kd == 0.0f;
    damping = damping && m.kp == 0.0f && m.kd == 8.0f;
    hold = hold && m.kp == static_cast<float>(g1::kJoints[j].hold_kp);
    active = active && m.kp == active_kp(j);
  }
  return zero      ? Kind::kZeroTorque
         : damping ? Kind::kDamping
         : active  ? Kind::kActive
         : hold    ? Kind::kHold
                   : Kind::kOther;
}

// What arrived on rt/lowcmd (vendor thread): counts, and every change of kind with its arrival time.
struct LowCmdLog {
  std::mutex mutex;
  long received = 0, bad_crc = 0, non_finite = 0, wrong_mode_machine = 0;
  std::vector<std::pair<Clock::time_point, Kind>> changes;

  void on(const LowCmd& c) {
    const auto t = Clock::now();
    std::lock_guard lock(mutex);
    ++received;
    if (!scenebot::robot::crc_ok(c)) ++bad_crc;
    if (c.mode_machine != g1::kModeMachine29Dof) ++wrong_mode_machine;
    for (const auto& m : c.motor_cmd) {
      if (!std::isfinite(m.q) || !std::isfinite(m.dq) || !std::isfinite(m.tau) || !std::isfinite(m.kp) ||
          !std::isfinite(m.kd)) {
        ++non_finite;
        break;
      }
    }
    const Kind k = classify(c);
    if (changes.empty() || changes.back().second != k) changes.emplace_back(t, k);
  }
  Kind kind() {
    std::lock_guard lock(mutex);
    return changes.empty() ? Kind::kOther : changes.back().second;
  }
  // The first change to `k` after `since`.
  std::optional<Clock::time_point> first(Kind k, Clock::time_point since) {
    std::lock_guard lock(mutex);
    for (const auto& [t, kind] : changes) {
      if (t > since && kind == k) return t;
    }
    return std::nullopt;
  }
  // Kinds seen after `since` (the one in force at `since` included).
  std::vector<Kind> kinds_since(Clock::time_point since) {
    std::lock_guard lock(mutex);
    std::vector<Kind> out;
    for (std::size_t i = 0; i < changes.size(); ++i) {
      const bool last_before = i + 1 < changes.size() ? changes[i + 1].first > since : true;
      if (changes[i].first > since || last_before) out.push_back(changes[i].second);
    }
    return out;
  }
  std::string history() {
    std::lock_guard lock(mutex);
    std::string s;
    const auto t0 = changes.empty() ? Clock::now() : changes.front().first;
    for (const auto& [t, k] : changes) {
      s += "  " + std::to_string(std::chrono::duration<double>(t - t0).count()) + " s: " + name(k) + "\n";
    }
    return s;
  }
};

// Pelvis height from rt/scenebot/ground_truth: the first sample, the extremes since the last reset, and
// the longest gap between arrivals since then (the sim's 200 Hz loop starved).
struct HeightLog {
  std::mutex mutex;
  long received = 0;
  double first = std::numeric_limits<double>::quiet_NaN();
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  Clock::time_point last_arrival{};
  Clock::duration max_gap{};
  void on(const scenebot::msg::GroundTruth& g) {
    const auto t = Clock::now();
    std::lock_guard lock(mutex);
    if (received++ == 0) first = g.root_pos_w[2];
    lo = std::min(lo, g.root_pos_w[2]);
    hi = std::max(hi, g.root_pos_w[2]);
    if (received > 1) max_gap = std::max(max_gap, t - last_arrival);
    last_arrival = t;
  }
  void reset() {
    std::lock_guard lock(mutex);
    lo = std::numeric_limits<double>::infinity();
    hi = -std::numeric_limits<double>::infinity();
    max_gap = {};
  }
};

// The bridge's republished state: counts and the newest joint angles / pelvis quaternion.
struct StateLog {
  std::mutex mutex;
  long joint_states = 0, imus = 0;
  scenebot::msg::JointState last_joints;
  scenebot::msg::Imu last_imu;
};

// JointTargets at 50 Hz on a thread while `on`; `nan_once` spoils the next one's q[3]. Records the longest
// gap between two publishes since reset_max_gap() (this process starved).
class TargetStream {
 public:
  explicit TargetStream(st::Publisher<scenebot::msg::JointTargets>& pub) : pub_(pub), thread_([this] { loop(); }) {}
  ~TargetStream() {
    quit_ = true;
    thread_.join();
  }
  TargetStream(const TargetStream&) = delete;
  TargetStream& operator=(const TargetStream&) = delete;
  std::atomic<bool> on{false};
  std::atomic<bool> nan_once{false};
  std::atomic<long> sent{0};
  std::atomic<long> sent_nan{0};
  Clock::time_point last_sent() const { return Clock::time_point(Clock::duration(last_sent_.load())); }
  Clock::duration max_gap() const { return Clock::duration(max_gap_.load()); }
  void reset_max_gap() { max_gap_ = 0; }

 private:
  void loop() {
    auto t = default_targets();
    auto next = Clock::now();
    std::optional<Clock::time_point> previous;
    while (!quit_) {
      if (!on) previous.reset();
      if (on) {
        ++t.seq;
        auto sample = t;
        if (nan_once.exchange(false)) {
          sample.q[3] = std::numeric_limits<float>::quiet_NaN();
          ++sent_nan;
        }
        pub_.publish(sample);
        const auto now = Clock::now();
        last_sent_ = now.time_since_epoch().count();
        if (previous) max_gap_ = std::max(max_gap_.load(), (now - *previous).count());
        previous = now;
        ++sent;
      }
      next += 20ms;
      std::this_thread::sleep_until(next);
    }
  }
  st::Publisher<scenebot::msg::JointTargets>& pub_;
  std::atomic<bool> quit_{false};
  std::atomic<Clock::rep> last_sent_{0};
  std::atomic<Clock::rep> max_gap_{0};
  std::thread thread_;
};

long parse_after(const std::string& out, const std::string& key) {
  const auto at = out.rfind(key);
  return at == std::string::npos ? -1 : std::atol(out.c_str() + at + key.size());
}

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  return st::detail::wait_until(done, timeout);
}

}  // namespace

TEST(RobotServiceWire, HoldsDampsWithinWatchdogAndNeverSendsNonFinite) {
  const std::string domain = std::to_string(test_domain());
  const std::string sim_dds = env_or("SCENEBOT_TEST_SIM_DDS", "cyclonedds");
  const std::string robot_dds = env_or("SCENEBOT_TEST_ROBOT_DDS", "cyclonedds");
  // the sim's band holds the pelvis: plain joint PD at the default pose cannot balance (ARCHITECTURE.md)
  Process sim({exe("scenebot-sim"), "--dds", sim_dds, "--domain", domain, "--band", "--no-lidar", "--seconds", "90"});
  ASSERT_TRUE(sim.wait_for_output("scenebot-sim: running", 20s)) << sim.output();

  st::TransportConfig config;
  config.vendor = st::parse_vendor(env_or("SCENEBOT_TEST_PEER_DDS", "cyclonedds"));
  config.domain_id = test_domain();
  auto participant = st::Participant::create(config);
  LowCmdLog cmds;
  HeightLog height;
  StateLog state;
  st::Subscriber<LowCmd> cmd_sub(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                                 [&](const LowCmd& c) { cmds.on(c); });
  st::Subscriber<scenebot::msg::GroundTruth> gt_sub(*participant, scenebot::topics::kGroundTruth, st::Qos::sensor(),
                                                    [&](const scenebot::msg::GroundTruth& g) { height.on(g); });
  st::Subscriber<scenebot::msg::JointState> js_sub(*participant, scenebot::topics::kJointState, st::Qos::sensor(),
                                                   [&](const scenebot::msg::JointState& j) {
                                                     std::lock_guard lock(state.mutex);
                                                     ++state.joint_states;
                                                     state.last_joints = j;
                                                   });
  st::Subscriber<scenebot::msg::Imu> imu_sub(*participant, scenebot::topics::kImu, st::Qos::sensor(),
                                             [&](const scenebot::msg::Imu& i) {
                                               std::lock_guard lock(state.mutex);
                                               ++state.imus;
                                               state.last_imu = i;
                                             });
  st::Publisher<scenebot::msg::JointTargets> target_pub(*participant, scenebot::topics::kJointTargets,
                                                        st::Qos::sensor());
  st::Publisher<scenebot::msg::EStop> arm_pub(*participant, scenebot::topics::kArm, st::Qos::command());
  st::Publisher<unitree_hg::msg::LowState> fake_state_pub(*participant, scenebot::topics::kLowState, st::Qos::sensor());
  ASSERT_TRUE(wait_for(
      [&] {
        std::lock_guard l(height.mutex);
        return height.received > 0;
      },
      20s))
      << "no ground truth from the sim\n"
      << sim.output();

  Process robot(
      {exe("scenebot-robot"), "--dds", robot_dds, "--domain", domain, "--arm", "--auto-active", "--seconds", "90"});
  ASSERT_TRUE(robot.wait_for_output("scenebot-robot: running", 20s)) << robot.output();
  // matched both ways: LowCmds prove sim -> robot -> us; ACTIVE on our targets proves us -> robot
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kHold; }, 20s))
      << "no hold-gain LowCmd (RAMP) within 20 s\n"
      << cmds.history() << robot.output() << sim.output();
  ASSERT_TRUE(target_pub.wait_for_subscribers(1, 10s));
  ASSERT_TRUE(arm_pub.wait_for_subscribers(1, 10s));
  TargetStream stream(target_pub);
  stream.on = true;
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kActive; }, 10s)) << "never ACTIVE on our targets\n"
                                                                           << cmds.history() << robot.output();

  // 1. hold: 3 s of ACTIVE at the default pose; meanwhile 20 LowStates with a bad CRC (tilted 90 deg,
  //    which would damp if they were taken) are dropped and counted. A machine so loaded that our 50 Hz
  //    stream or the sim's 200 Hz loop stalled for 50 ms or more (measured here) may rightly trip the
  //    bridge: then the operator re-arms and the hold is tried again, up to 3 times. Damping without
  //    such a stall fails at once.
  Clock::time_point hold_start, hold_end;
  std::vector<Kind> hold_kinds;
  long js_before = 0, imu_before = 0;
  int hold_attempts = 0;
  double z_first = 0, z_lo = 0, z_hi = 0;
  for (;;) {
    ++hold_attempts;
    hold_start = Clock::now();
    height.reset();
    stream.reset_max_gap();
    {
      std::lock_guard l(state.mutex);
      js_before = state.joint_states;
      imu_before = state.imus;
    }
    unitree_hg::msg::LowState fake{};
    fake.mode_machine = g1::kModeMachine29Dof;
    fake.imu_state.quaternion = {0.7071068f, 0.7071068f, 0.0f, 0.0f};
    scenebot::robot::seal(fake);
    fake.crc ^= 1u;
    for (int k = 0; k < 20; ++k) {
      fake_state_pub.publish(fake);
      std::this_thread::sleep_for(10ms);
    }
    std::this_thread::sleep_until(hold_start + 3s);
    hold_end = Clock::now();
    hold_kinds = cmds.kinds_since(hold_start);
    Clock::duration gt_gap;
    {
      std::lock_guard l(height.mutex);
      z_first = height.first;
      z_lo = height.lo;
      z_hi = height.hi;
      gt_gap = height.max_gap;
    }
    if (hold_kinds.size() == 1 && hold_kinds[0] == Kind::kActive) break;
    const double stream_gap_ms = std::chrono::duration<double, std::milli>(stream.max_gap()).count();
    const double gt_gap_ms = std::chrono::duration<double, std::milli>(gt_gap).count();
    const bool stalled = stream_gap_ms >= 50 || gt_gap_ms >= 50;
    std::printf(
        "hold attempt %d: left ACTIVE; longest gap between our targets %.1f ms, between ground-truth "
        "samples %.1f ms%s\n",
        hold_attempts, stream_gap_ms, gt_gap_ms, stalled ? " (a stalled machine: retrying)" : "");
    ASSERT_TRUE(stalled) << "left ACTIVE while holding, with no stall to explain it\n"
                         << cmds.history() << robot.output();
    ASSERT_LT(hold_attempts, 3) << "the machine stalled in every hold attempt\n" << cmds.history() << robot.output();
    arm_pub.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "robot_service_test", 0));
    ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kActive; }, 10s))
        << "not ACTIVE after re-arming for another hold attempt\n"
        << cmds.history() << robot.output();
  }
  double worst_joint_err = 0;
  long js_hold = 0, imu_hold = 0;
  double quat_norm = 0;
  {
    std::lock_guard l(state.mutex);
    js_hold = state.joint_states - js_before;
    imu_hold = state.imus - imu_before;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      worst_joint_err = std::max(worst_joint_err, std::fabs(state.last_joints.q[j] - g1::kJoints[j].default_rad));
    }
    for (float v : state.last_imu.pelvis.quat_wxyz) quat_norm += double(v) * v;
    quat_norm = std::sqrt(quat_norm);
  }
  const double hold_s = std::chrono::duration<double>(hold_end - hold_start).count();

  // 2. the targets stop: damping (kp 0, kd 8) within the watchdog's 60 ms of the last one
  stream.on = false;
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kDamping; }, 2s)) << "no damping after the targets stopped\n"
                                                                           << cmds.history() << robot.output();
  const auto last_target = stream.last_sent();
  const auto damped_at = cmds.first(Kind::kDamping, last_target);
  ASSERT_TRUE(damped_at.has_value()) << cmds.history() << robot.output();
  const double latency_ms = std::chrono::duration<double, std::milli>(*damped_at - last_target).count();

  // 3. targets again: still damping (re-arm is the operator's); then the operator arms -> RAMP -> ACTIVE
  const auto resume = Clock::now();
  stream.on = true;
  std::this_thread::sleep_for(500ms);
  const auto resumed_kinds = cmds.kinds_since(resume);
  arm_pub.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "robot_service_test", 0));
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kActive; }, 10s))
      << "not ACTIVE again after the operator's arm\n"
      << cmds.history() << robot.output();

  // 4. one NaN target: damping at once; nothing non-finite on rt/lowcmd, ever
  std::this_thread::sleep_for(200ms);
  const auto nan_at = Clock::now();
  stream.nan_once = true;
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kDamping; }, 1s)) << "no damping after a NaN target\n"
                                                                           << cmds.history() << robot.output();
  const double nan_latency_ms =
      std::chrono::duration<double, std::milli>(*cmds.first(Kind::kDamping, nan_at) - nan_at).count();
  std::this_thread::sleep_for(300ms);  // good targets keep coming: still damping
  const auto after_nan = cmds.kinds_since(nan_at + 100ms);

  // 5. lost LowState: re-armed and ACTIVE, the sim is stopped for 200 ms (targets keep coming): damping
  arm_pub.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "robot_service_test", 0));
  ASSERT_TRUE(wait_for([&] { return cmds.kind() == Kind::kActive; }, 10s)) << "not ACTIVE after the second re-arm\n"
                                                                           << cmds.history() << robot.output();
  const auto stop_at = Clock::now();
  sim.kill_now(SIGSTOP);
  std::this_thread::sleep_for(200ms);
  sim.kill_now(SIGCONT);
  const bool lost_lowstate_seen = robot.wait_for_output("ACTIVE -> DAMPING (lowstate lost)", 2s);
  const auto lost_damped_at = cmds.first(Kind::kDamping, stop_at);
  stream.on = false;

  robot.kill_now(SIGINT);
  const int robot_rc = robot.wait(15s);
  sim.kill_now(SIGINT);
  const int sim_rc = sim.wait(15s);
  long received, bad_crc, non_finite, wrong_mode;
  {
    std::lock_guard l(cmds.mutex);
    received = cmds.received;
    bad_crc = cmds.bad_crc;
    non_finite = cmds.non_finite;
    wrong_mode = cmds.wrong_mode_machine;
  }
  const long robot_bad_crc = parse_after(robot.output(), "bad crc ");
  const long robot_non_finite = parse_after(robot.output(), "non-finite ");
  const long sim_bad_crc = parse_after(sim.output(), "bad crc ");
  const long sim_bad_value = parse_after(sim.output(), "bad value ");
  std::printf(
      "robot %s, sim %s: hold %.1f s, pelvis z %.4f m at start, [%.4f, %.4f] while holding; worst joint error "
      "%.4f rad; joint_state %ld, imu %ld while holding\n",
      robot_dds.c_str(), sim_dds.c_str(), hold_s, z_first, z_lo, z_hi, worst_joint_err, js_hold, imu_hold);
  std::printf(
      "damping %.1f ms after the last target (bound %lld + %lld ms slack); %.1f ms after a NaN target; "
      "lowcmd %ld received, bad crc %ld, non-finite %ld; robot dropped %ld bad-crc lowstates of %d sent, "
      "%ld non-finite targets of %ld sent; sim saw bad crc %ld, bad value %ld\n",
      latency_ms, static_cast<long long>(kWatchdog.count()), static_cast<long long>(kLatencySlack.count()),
      nan_latency_ms, received, bad_crc, non_finite, robot_bad_crc, 20 * hold_attempts, robot_non_finite,
      stream.sent_nan.load(), sim_bad_crc, sim_bad_value);
  if (lost_damped_at) {
    std::printf("lost lowstate: damping %.1f ms after the sim was stopped (timeout 60 ms)\n",
                std::chrono::duration<double, std::milli>(*lost_damped_at - stop_at).count());
  }
  SCOPED_TRACE("lowcmd kinds:\n" + cmds.history() + "robot output:\n" + robot.output() + "sim output:\n" +
               sim.output());

  // holding: only ACTIVE commands, the pelvis where it started, the joints at the default pose
  ASSERT_EQ(hold_kinds.size(), 1u) << "the command changed kind while holding";
  EXPECT_EQ(hold_kinds[0], Kind::kActive);
  EXPECT_LT(std::fabs(z_lo - z_first), 0.03);
  EXPECT_LT(std::fabs(z_hi - z_first), 0.03);
  EXPECT_LT(worst_joint_err, 0.1);
  EXPECT_GT(js_hold, static_cast<long>(100 * hold_s));  // 200 Hz from the sim, best effort
  EXPECT_GT(imu_hold, static_cast<long>(100 * hold_s));
  EXPECT_NEAR(quat_norm, 1.0, 1e-3);
  // the watchdog
  const double bound_ms = std::chrono::duration<double, std::milli>(kWatchdog + kLatencySlack).count();
  EXPECT_LE(latency_ms, bound_ms);
  // re-arm needs the operator
  ASSERT_EQ(resumed_kinds.size(), 1u) << "left DAMPING without the operator";
  EXPECT_EQ(resumed_kinds[0], Kind::kDamping);
  // the NaN target
  EXPECT_EQ(stream.sent_nan.load(), 1);
  EXPECT_EQ(robot_non_finite, 1);
  ASSERT_EQ(after_nan.size(), 1u);
  EXPECT_EQ(after_nan[0], Kind::kDamping);
  // the lost LowState
  EXPECT_TRUE(lost_lowstate_seen);
  EXPECT_TRUE(lost_damped_at.has_value());
  // the wire, for the whole run
  EXPECT_GT(received, 2000);  // 500 Hz for ~10 s, best effort
  EXPECT_EQ(non_finite, 0);
  EXPECT_EQ(bad_crc, 0);
  EXPECT_EQ(wrong_mode, 0);
  EXPECT_GE(robot_bad_crc, 15);  // best effort on loopback: a few may be lost, none taken
  EXPECT_LE(robot_bad_crc, 20 * hold_attempts);
  EXPECT_EQ(sim_bad_crc, 0);
  EXPECT_EQ(sim_bad_value, 0);
  EXPECT_EQ(robot_rc, 0);
  EXPECT_EQ(sim_rc, 0);
  EXPECT_NE(robot.output().find("final state DAMPING"), std::string::npos);
}
