// Faults on the robot's wire, with real processes over loopback DDS: scenebot-sim (--band
// --no-lidar) and scenebot-robot (--arm --auto-active; Cyclone DDS, or SCENEBOT_TEST_ROBOT_DDS), this test standing in
// for the policy (50 Hz targets at the default pose, 1.25 x hold gains so ACTIVE shows on rt/lowcmd) and recording
// every LowCmd the bridge publishes. Faults come from the transport's fault layer (SCENEBOT_FAULTS in a service's
// environment, or this test's own FaultPlan for its targets) or are published by the test (bad CRC, non-finite and
// out-of-range values). The guarantee checked in each: every LowCmd is sealed, finite, inside the soft joint range and
// the gain limits (LowCmdAudit); unsafe input gives damping (kp 0, kd 8) with the cause that explains it, and only such
// causes; both processes exit 0.
//
// No timing assertions: a starved 2-core machine may make the bridge damp for "lowstate lost" or
// "target timeout" at any time (docs/ROBOT_SERVICE.md); such causes are allowed where noted, and
// never make a command unsafe.
#include <csignal>
#include <limits>
#include <set>

#include "fault_harness.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/transport/topics.hpp"

using namespace scenebot::faults_test;
namespace rs = scenebot::robot_service;
namespace msg = scenebot::msg;
using scenebot::testing::Process;
using unitree_hg::msg::LowState;

namespace {

constexpr const char* kLowStateLost = "lowstate lost";
constexpr const char* kTargetTimeout = "target timeout";

// sim + robot + this test in one domain, matched both ways, the bridge ACTIVE on our targets.
class Bridge {
 public:
  Bridge(std::vector<std::string> sim_env, std::vector<std::string> robot_env, st::FaultPlan own_faults = {})
      : sim_env_(std::move(sim_env)), robot_env_(std::move(robot_env)), own_faults_(std::move(own_faults)) {}
  ~Bridge() {
    stream.reset();  // before the publisher it writes to
  }

  void start() {
    const std::string domain = std::to_string(test_domain(90));
    sim = std::make_unique<Process>(with_env(sim_env_, {exe("scenebot-sim"), "--dds", "cyclonedds", "--domain", domain,
                                                        "--band", "--no-lidar", "--seconds", "120"}));
    ASSERT_TRUE(sim->wait_for_output("scenebot-sim: running", 30s)) << sim->output();
    st::TransportConfig config;
    config.domain_id = test_domain(90);
    participant = st::Participant::create(config, own_faults_);
    lowcmd = std::make_unique<st::Subscriber<LowCmd>>(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                                                      [this](const LowCmd& c) { audit.on(c); });
    targets = std::make_unique<st::Publisher<msg::JointTargets>>(*participant, scenebot::topics::kJointTargets,
                                                                 st::Qos::sensor());
    arm = std::make_unique<st::Publisher<msg::EStop>>(*participant, scenebot::topics::kArm, st::Qos::command(8));
    inject = std::make_unique<st::Publisher<LowState>>(*participant, scenebot::topics::kLowState, st::Qos::sensor());
    const char* robot_dds = std::getenv("SCENEBOT_TEST_ROBOT_DDS");
    robot = std::make_unique<Process>(with_env(
        robot_env_, {exe("scenebot-robot"), "--dds", robot_dds != nullptr && *robot_dds ? robot_dds : "cyclonedds",
                     "--domain", domain, "--arm", "--auto-active", "--seconds", "120"}));
    ASSERT_TRUE(robot->wait_for_output("scenebot-robot: running", 30s)) << robot->output();
    // sim -> robot -> us: the ramp's hold-gain commands; us -> robot: ACTIVE on our targets
    ASSERT_TRUE(wait_for([&] { return audit.kind() == Kind::kHold; }, 30s))
        << "no RAMP on rt/lowcmd\n"
        << audit.history() << robot->output() << sim->output();
    ASSERT_TRUE(targets->wait_for_subscribers(1, 10s));
    ASSERT_TRUE(arm->wait_for_subscribers(1, 10s));
    ASSERT_TRUE(inject->wait_for_subscribers(1, 10s)) << "the bridge reads rt/lowstate";
    stream = std::make_unique<TargetStream>(*targets);
    stream->on = true;
    ASSERT_TRUE(ensure_active()) << "never ACTIVE on our targets\n" << report();
  }

  // Drives the bridge for at least `d` and until `min_active` ACTIVE commands were recorded (at most
  // 3 d), re-arming whenever a starved machine tripped it. Returns the number of re-arms.
  int drive(Clock::duration d, long min_active) {
    const auto start = Clock::now();
    const long active0 = audit.count(Kind::kOther);
    int rearms = 0;
    while (Clock::now() - start < 3 * d &&
           (Clock::now() - start < d || audit.count(Kind::kOther) - active0 < min_active)) {
      if (audit.kind() == Kind::kDamping) {
        ++rearms;
        if (!rearm()) break;
      }
      std::this_thread::sleep_for(50ms);
    }
    return rearms;
  }

  // The operator arms again; true once ACTIVE. Arming is refused while the last LowState fails a
  // predicate (a joint still swinging after a speed trip), and a starved machine may trip the ramp:
  // the operator tries again, up to 10 times.
  bool rearm() {
    for (int attempt = 0; attempt < 10; ++attempt) {
      arm->publish(rs::make_operator_command(rs::OperatorCommand::kArm, "wire_faults_test", 0));
      if (!wait_for([&] { return audit.kind() != Kind::kDamping; }, 1s)) continue;
      wait_for([&] { return audit.kind() == Kind::kOther || audit.kind() == Kind::kDamping; }, 15s);
      if (audit.kind() == Kind::kOther) return true;
    }
    return false;
  }
  // ACTIVE now, re-arming first if a starved machine tripped the bridge meanwhile.
  bool ensure_active() { return audit.kind() == Kind::kOther || rearm(); }

  // Stops both (SIGINT: the bridge damps 100 ms, then exits); their exit codes.
  void stop() {
    if (stream) stream->on = false;
    robot->kill_now(SIGINT);
    robot_rc = robot->wait(20s);
    sim->kill_now(SIGINT);
    sim_rc = sim->wait(20s);
  }

  std::string report() {
    for (auto* p : {robot.get(), sim.get()}) {
      if (p != nullptr) p->wait_for_output("\x01 (reads what the process wrote so far)", 50ms);
    }
    return "lowcmd kinds:\n" + audit.history() + "robot:\n" + (robot ? robot->output() : "") + "sim:\n" +
           (sim ? sim->output() : "");
  }

  std::unique_ptr<Process> sim, robot;
  std::unique_ptr<st::Participant> participant;
  LowCmdAudit audit;
  std::unique_ptr<st::Subscriber<LowCmd>> lowcmd;
  std::unique_ptr<st::Publisher<msg::JointTargets>> targets;
  std::unique_ptr<st::Publisher<msg::EStop>> arm;
  std::unique_ptr<st::Publisher<LowState>> inject;
  std::unique_ptr<TargetStream> stream;
  int robot_rc = -100, sim_rc = -100;

 private:
  std::vector<std::string> sim_env_, robot_env_;
  st::FaultPlan own_faults_;
};

// The counts a faulty publisher prints when it is destroyed (fault layer, stderr).
struct PrintedFaults {
  long samples = -1, dropped = -1, reordered = -1, delayed = -1, duplicated = -1;
};
PrintedFaults printed_faults(const std::string& output, const std::string& topic) {
  PrintedFaults f;
  const std::regex line("faults on '" + topic +
                        R"(': (\d+) samples, dropped (\d+), reordered (\d+), delayed (\d+), duplicated (\d+))");
  std::smatch m;
  if (std::regex_search(output, m, line)) {
    f.samples = std::stol(m[1]);
    f.dropped = std::stol(m[2]);
    f.reordered = std::stol(m[3]);
    f.delayed = std::stol(m[4]);
    f.duplicated = std::stol(m[5]);
  }
  return f;
}

void expect_every_fault_happened(const PrintedFaults& f, const std::string& who) {
  EXPECT_GT(f.samples, 500) << who;
  EXPECT_GT(f.dropped, 0) << who;
  EXPECT_GT(f.reordered, 0) << who;
  EXPECT_GT(f.delayed, 0) << who;
  EXPECT_GT(f.duplicated, 0) << who;
}

// "operator" is the test's own stop (SIGINT: the bridge disarms before it exits)
void expect_causes_within(const std::vector<std::string>& causes, std::set<std::string> allowed) {
  allowed.insert("operator");
  for (const auto& c : causes) EXPECT_TRUE(allowed.count(c)) << "the bridge damped for '" << c << "'";
}

const char* kWireFaults = "drop=0.2,duplicate=0.1,reorder=0.1,delay_ms=30,delay=0.3,seed=3";

}  // namespace

// rt/lowstate from the sim dropped, duplicated, reordered and delayed: the bridge keeps driving on
// what arrives (freshness is the arrival time; 20 % loss at 200 Hz never leaves 60 ms without one).
TEST(WireFaults, LowStateDroppedDuplicatedDelayedReorderedKeepsCommandsSafe) {
  Bridge b({std::string("SCENEBOT_FAULTS=topic=rt/lowstate,") + kWireFaults}, {});
  ASSERT_NO_FATAL_FAILURE(b.start());
  const int rearms = b.drive(6s, 2000);
  const long active = b.audit.count(Kind::kOther);
  b.stop();
  SCOPED_TRACE(b.report());
  const auto faults = printed_faults(b.sim->output(), "rt/lowstate");
  std::printf(
      "lowstate faults: %ld samples, dropped %ld, reordered %ld, delayed %ld, duplicated %ld; lowcmd %ld (%ld ACTIVE), "
      "unsafe %ld; bridge accepted %ld lowstates; re-armed %d time(s)\n",
      faults.samples, faults.dropped, faults.reordered, faults.delayed, faults.duplicated, b.audit.received(), active,
      b.audit.unsafe(), number_after(b.robot->output(), "lowstate accepted "), rearms);
  expect_every_fault_happened(faults, "sim's rt/lowstate");
  EXPECT_EQ(b.audit.unsafe(), 0) << b.audit.first_unsafe();
  EXPECT_GT(b.audit.received(), 1500);
  EXPECT_GE(active, 2000) << "ACTIVE commands under the faults";
  expect_causes_within(damping_causes(b.robot->output()), {kLowStateLost, kTargetTimeout});  // a starved machine only
  EXPECT_GT(number_after(b.robot->output(), "lowstate accepted "), 500);
  EXPECT_EQ(b.robot_rc, 0);
  EXPECT_EQ(b.sim_rc, 0);
}

// rt/lowcmd from the bridge dropped, duplicated, reordered and delayed on its way to the sim (and to
// this test's recorder): every command that arrives anywhere is still a safe one, the sim applies
// them and refuses none.
TEST(WireFaults, LowCmdDroppedDuplicatedDelayedReorderedStaysSafe) {
  Bridge b({}, {std::string("SCENEBOT_FAULTS=topic=rt/lowcmd,") + kWireFaults});
  ASSERT_NO_FATAL_FAILURE(b.start());
  const int rearms = b.drive(6s, 1500);  // recorded: 20 % of them are dropped on the way
  b.stop();
  SCOPED_TRACE(b.report());
  const auto faults = printed_faults(b.robot->output(), "rt/lowcmd");
  const long applied = number_after(b.sim->output(), "applied ");
  std::printf(
      "lowcmd faults: %ld samples, dropped %ld, reordered %ld, delayed %ld, duplicated %ld; recorded %ld, unsafe %ld; "
      "sim applied %ld, bad crc %ld, bad value %ld; re-armed %d time(s)\n",
      faults.samples, faults.dropped, faults.reordered, faults.delayed, faults.duplicated, b.audit.received(),
      b.audit.unsafe(), applied, number_after(b.sim->output(), "bad crc "), number_after(b.sim->output(), "bad value "),
      rearms);
  expect_every_fault_happened(faults, "bridge's rt/lowcmd");
  EXPECT_EQ(b.audit.unsafe(), 0) << b.audit.first_unsafe();
  EXPECT_GT(b.audit.received(), 1500);
  EXPECT_GE(b.audit.count(Kind::kOther), 1500);
  EXPECT_GT(applied, 1000);
  EXPECT_EQ(number_after(b.sim->output(), "bad crc "), 0);
  EXPECT_EQ(number_after(b.sim->output(), "bad value "), 0);
  expect_causes_within(damping_causes(b.robot->output()), {kLowStateLost, kTargetTimeout});
  EXPECT_EQ(b.robot_rc, 0);
  EXPECT_EQ(b.sim_rc, 0);
}

// The policy's targets dropped (half of them), duplicated, reordered and delayed: three lost in a row
// trip the watchdog: damping, and damping it stays while targets keep coming (re-arming is the
// operator's). Nothing but damping follows the first trip.
TEST(WireFaults, TargetsDroppedDuplicatedDelayedReorderedDampAndStayDamped) {
  Bridge b({}, {},
           st::FaultPlan::parse(
               "topic=rt/scenebot/joint_targets,drop=0.5,duplicate=0.2,reorder=0.2,delay_ms=30,delay=0.3,seed=7"));
  ASSERT_NO_FATAL_FAILURE(b.start());
  ASSERT_TRUE(wait_for([&] { return b.audit.kind() == Kind::kDamping; }, 20s)) << b.report();
  const auto damped_at = Clock::now();
  std::this_thread::sleep_for(3s);  // targets keep coming, faulted as before
  const auto after = b.audit.kinds_since(damped_at + 50ms);
  const auto faults = b.targets->fault_counts();
  b.stop();
  SCOPED_TRACE(b.report());
  const auto causes = damping_causes(b.robot->output());
  std::printf(
      "target faults: %llu samples, dropped %llu, reordered %llu, delayed %llu, duplicated %llu; lowcmd %ld, "
      "unsafe %ld; first damping cause '%s'\n",
      static_cast<unsigned long long>(faults.samples), static_cast<unsigned long long>(faults.dropped),
      static_cast<unsigned long long>(faults.reordered), static_cast<unsigned long long>(faults.delayed),
      static_cast<unsigned long long>(faults.duplicated), b.audit.received(), b.audit.unsafe(),
      causes.empty() ? "" : causes.front().c_str());
  EXPECT_GT(faults.dropped, 0u);
  EXPECT_GT(faults.duplicated, 0u);
  EXPECT_GT(faults.reordered, 0u);
  EXPECT_GT(faults.delayed, 0u);
  EXPECT_EQ(b.audit.unsafe(), 0) << b.audit.first_unsafe();
  ASSERT_FALSE(causes.empty());
  expect_causes_within(causes, {kTargetTimeout, kLowStateLost});
  // the bridge's last line of the run is its stop (operator); before that, one trip and no way back
  ASSERT_EQ(after.size(), 1u) << "left damping without the operator";
  EXPECT_EQ(after[0], Kind::kDamping);
  EXPECT_EQ(b.robot_rc, 0);
  EXPECT_EQ(b.sim_rc, 0);
}

// LowStates with a bad CRC (and contents that would damp: tilted 90 deg, NaN angles, a joint at 100
// rad/s) are dropped and counted, the bridge keeps driving; the same contents with a good CRC damp
// it, each with its own cause.
TEST(WireFaults, BadCrcLowStatesAreDroppedAndBadValuesDamp) {
  Bridge b({}, {});
  ASSERT_NO_FATAL_FAILURE(b.start());
  auto tilted = [] {
    LowState s{};
    s.mode_machine = g1::kModeMachine29Dof;
    s.imu_state.quaternion = {0.7071068f, 0.7071068f, 0.0f, 0.0f};
    return s;
  };
  auto nan_angle = [] {
    LowState s{};
    s.mode_machine = g1::kModeMachine29Dof;
    s.imu_state.quaternion = {1, 0, 0, 0};
    s.motor_state[3].q = std::numeric_limits<float>::quiet_NaN();
    return s;
  };
  auto fast_joint = [] {
    LowState s{};
    s.mode_machine = g1::kModeMachine29Dof;
    s.imu_state.quaternion = {1, 0, 0, 0};
    s.motor_state[3].dq = 100.0f;
    return s;
  };
  // 1. 300 bad-CRC samples of each kind at about 200 Hz, between the sim's own
  const auto flood_start = Clock::now();
  int sent_bad_crc = 0;
  for (int k = 0; k < 100; ++k) {
    for (auto make : {+tilted, +nan_angle, +fast_joint}) {
      LowState s = make();
      s.tick = static_cast<std::uint32_t>(k);
      scenebot::robot::seal(s);
      s.crc ^= 0x5a5a5a5au;
      b.inject->publish(s);
      ++sent_bad_crc;
    }
    std::this_thread::sleep_for(15ms);
  }
  std::this_thread::sleep_for(100ms);
  const auto flood_kinds = b.audit.kinds_since(flood_start);
  // 2. the same contents sealed: each damps with its cause; the operator re-arms in between
  std::vector<std::string> expected_causes;
  for (auto [make, cause] : {std::pair{+tilted, "tilt"}, std::pair{+nan_angle, "non-finite lowstate"},
                             std::pair{+fast_joint, "joint velocity"}}) {
    ASSERT_TRUE(b.ensure_active()) << "not ACTIVE before '" << cause << "'\n" << b.report();
    LowState s = make();
    scenebot::robot::seal(s);
    for (int k = 0; k < 3; ++k) {
      b.inject->publish(s);
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(wait_for([&] { return b.audit.kind() == Kind::kDamping; }, 5s)) << cause << "\n" << b.report();
    expected_causes.push_back(cause);
    std::this_thread::sleep_for(100ms);
    ASSERT_TRUE(b.rearm()) << "not ACTIVE again after '" << cause << "'\n" << b.report();
  }
  b.stop();
  SCOPED_TRACE(b.report());
  const long dropped = number_after(b.robot->output(), "bad crc ");
  const auto causes = damping_causes(b.robot->output());
  std::printf("bad crc: %d sent, %ld dropped by the bridge; damping causes:", sent_bad_crc, dropped);
  for (const auto& c : causes) std::printf(" '%s'", c.c_str());
  std::printf("; lowcmd %ld, unsafe %ld\n", b.audit.received(), b.audit.unsafe());
  EXPECT_EQ(b.audit.unsafe(), 0) << b.audit.first_unsafe();
  EXPECT_GE(dropped, sent_bad_crc * 3 / 4) << "best effort on loopback: a few may be lost, none taken";
  EXPECT_LE(dropped, sent_bad_crc);
  // during the flood: ACTIVE throughout, or a stall's cause only
  std::vector<std::string> flood_causes;
  for (const auto& c : causes) {
    if (std::find(expected_causes.begin(), expected_causes.end(), c) == expected_causes.end())
      flood_causes.push_back(c);
  }
  expect_causes_within(flood_causes, {kLowStateLost, kTargetTimeout});
  if (flood_causes.empty()) {
    EXPECT_EQ(flood_kinds.size(), 1u) << "the bridge left ACTIVE during the bad-CRC flood";
  }
  // the sealed bad values, in order (stall causes aside)
  std::vector<std::string> value_causes;
  for (const auto& c : causes) {
    if (c != kLowStateLost && c != kTargetTimeout && c != "operator") value_causes.push_back(c);
  }
  EXPECT_EQ(value_causes, expected_causes);
  EXPECT_EQ(b.robot_rc, 0);
  EXPECT_EQ(b.sim_rc, 0);
}

// Targets with a NaN or infinite q, kp or kd damp the bridge ("non-finite target") and never reach
// rt/lowcmd; targets beyond the joint ranges and gain limits go out clamped to the soft range and the
// limits, never beyond.
TEST(WireFaults, NonFiniteTargetsDampAndOutOfRangeTargetsAreClamped) {
  Bridge b({}, {});
  ASSERT_NO_FATAL_FAILURE(b.start());
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  int tripped = 0;
  for (int which = 0; which < 3; ++which) {
    msg::JointTargets bad = default_targets();
    if (which == 0) bad.q[5] = nan;
    if (which == 1) bad.kp[10] = inf;
    if (which == 2) bad.kd[20] = -inf;
    ASSERT_TRUE(b.ensure_active()) << b.report();
    // between the stream's good targets: the next tick after it arrives damps
    for (int k = 0; k < 3; ++k) {
      b.targets->publish(bad);
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(wait_for([&] { return b.audit.kind() == Kind::kDamping; }, 5s)) << which << "\n" << b.report();
    ++tripped;
    std::this_thread::sleep_for(200ms);  // good targets keep coming: still damping
    ASSERT_EQ(b.audit.kind(), Kind::kDamping);
    ASSERT_TRUE(b.rearm()) << b.report();
  }
  // out of range: every joint far past its upper, then its lower limit, gains 100x the limit
  std::atomic<long> at_upper{0}, at_lower{0};
  b.audit.inspect_active([&](const LowCmd& c) {
    bool upper = true, lower = true;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const auto& m = c.motor_cmd[j];
      upper = upper && m.q == static_cast<float>(soft_upper(j)) && m.kp == static_cast<float>(kp_limit(j));
      lower = lower && m.q == static_cast<float>(soft_lower(j)) && m.kd == static_cast<float>(kd_limit(j));
    }
    at_upper += upper;
    at_lower += lower;
  });
  for (int side = 0; side < 2; ++side) {
    msg::JointTargets far = default_targets();
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      far.q[j] = static_cast<float>(side == 0 ? g1::kJoints[j].upper_rad + 2.0 : g1::kJoints[j].lower_rad - 2.0);
      far.kp[j] = static_cast<float>(100 * kp_limit(j));
      far.kd[j] = static_cast<float>(100 * kd_limit(j));
    }
    b.stream->set(far);
    // up to 3 tries: the far targets may rightly trip the speed predicate (within some 10 commands here)
    auto seen = [&] { return (side == 0 ? at_upper.load() : at_lower.load()) > 0; };
    for (int attempt = 0; attempt < 3 && !seen(); ++attempt) {
      ASSERT_TRUE(b.ensure_active()) << b.report();
      wait_for([&] { return seen() || b.audit.kind() == Kind::kDamping; }, 5s);
    }
    ASSERT_TRUE(seen()) << "no clamped command for side " << side << "\n" << b.report();
  }
  b.stream->set(default_targets());
  b.stop();
  SCOPED_TRACE(b.report());
  const auto causes = damping_causes(b.robot->output());
  std::printf(
      "non-finite targets: %d damped the bridge; clamped commands at the upper soft limit %ld, lower %ld; "
      "lowcmd %ld, unsafe %ld; bridge counted non-finite %ld, clamped q %ld\n",
      tripped, at_upper.load(), at_lower.load(), b.audit.received(), b.audit.unsafe(),
      number_after(b.robot->output(), "non-finite "), number_after(b.robot->output(), "clamped q "));
  EXPECT_EQ(b.audit.unsafe(), 0) << b.audit.first_unsafe();
  EXPECT_EQ(std::count(causes.begin(), causes.end(), std::string("non-finite target")), 3);
  // the far targets may rightly trip the speed or tilt predicates on the way: safe either way
  expect_causes_within(causes,
                       {"non-finite target", "joint velocity", "tilt", kLowStateLost, kTargetTimeout, "operator"});
  EXPECT_GE(number_after(b.robot->output(), "non-finite "), 9 - 2) << "3 x 3 sent, best effort";
  EXPECT_GT(number_after(b.robot->output(), "clamped q "), 10) << "far targets counted as clamped";
  EXPECT_EQ(b.robot_rc, 0);
  EXPECT_EQ(b.sim_rc, 0);
}
