// Clock jumps, with real processes over loopback DDS: scenebot-robot (--arm --auto-active),
// scenebot-fusion and scenebot-policy (the committed standing policy), this test standing in for the
// robot's hardware (rt/lowstate at 200 Hz, sealed, its `tick` under the test's control), for the
// odometry (poses at 10 Hz stamped on the tick's clock, as scenebot-odometry stamps them) and for
// the reference streamer (frames at 50 Hz, their stamps under the test's control). It records every
// root state fusion publishes and every LowCmd the bridge publishes.
//
// The tick goes back 10 s (the robot's clock restarted), forward 100 s (re-synced), and one sample
// jumps 1000 s ahead between normal ones (a glitch); the reference's stamps jump 1000 s ahead and
// back to zero. Guaranteed: fusion follows the new clock (root states stamped on it resume after
// the next odometry pose) and never publishes a state extrapolated across a jump or held from the old
// clock; the policy ignores the reference's stamp (freshness is arrival time); every LowCmd is safe;
// no service crashes.
#include <csignal>
#include <filesystem>

#include "fault_harness.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/transport/topics.hpp"

using namespace scenebot::faults_test;
namespace rs = scenebot::robot_service;
namespace msg = scenebot::msg;
namespace fs = std::filesystem;
using scenebot::testing::Process;
using unitree_hg::msg::LowState;

namespace {

constexpr double kStandZ = 0.78;
constexpr std::uint64_t kMs = 1'000'000;  // ns

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

// The robot, the odometry and the reference streamer, on one 5 ms thread. `tick_offset_ms` shifts the
// LowState tick (and the odometry stamps on its clock); `glitch` sends one LowState 1000 s ahead.
class FakeRobot {
 public:
  FakeRobot(st::Participant& p)
      : low_state_(p, scenebot::topics::kLowState, st::Qos::sensor()),
        odometry_(p, scenebot::topics::kOdometry, st::Qos::sensor()),
        reference_(p, scenebot::topics::kReference, st::Qos::sensor()) {}
  ~FakeRobot() {
    quit_ = true;
    if (thread_.joinable()) thread_.join();
  }
  void start() {
    thread_ = std::thread([this] { loop(); });
  }
  bool matched() {
    return low_state_.wait_for_subscribers(2, 20s) && odometry_.wait_for_subscribers(1, 20s) &&
           reference_.wait_for_subscribers(1, 20s);
  }
  std::atomic<std::int64_t> tick_offset_ms{0};
  std::atomic<bool> glitch{false};
  std::atomic<std::int64_t> reference_offset_ns{0};
  /// The tick of the newest LowState sent (ms), and the glitch's.
  std::atomic<std::uint32_t> last_tick{0}, glitch_tick{0};
  std::atomic<long> steps{0};

 private:
  void loop() {
    LowState s{};
    s.mode_machine = g1::kModeMachine29Dof;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j)
      s.motor_state[j].q = static_cast<float>(g1::kJoints[j].default_rad);
    s.imu_state.quaternion = {1, 0, 0, 0};
    s.imu_state.accelerometer = {0.05f, 0.0f, 9.81f};  // a small accelerometer bias, as a real IMU has
    msg::ReferenceFrame ref;
    ref.clip = "clock_jump_test";
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) ref.joint_pos[j] = static_cast<float>(g1::kJoints[j].default_rad);
    ref.root_pos_w = {0, 0, static_cast<float>(kStandZ)};
    ref.root_quat_wxyz = {1, 0, 0, 0};
    ref.head_b.position = {0.05f, 0, 0.45f};
    ref.left_wrist_b.position = {0.2f, 0.2f, 0.05f};
    ref.right_wrist_b.position = {0.2f, -0.2f, 0.05f};
    ref.head_b.quat_wxyz = ref.left_wrist_b.quat_wxyz = ref.right_wrist_b.quat_wxyz = {1, 0, 0, 0};
    msg::Odometry od;
    od.position_w = {0, 0, kStandZ};
    od.quat_wxyz = {1, 0, 0, 0};
    od.pose_cov[35] = 1e-4;
    auto next = Clock::now();
    for (std::int64_t k = 0; !quit_; ++k) {
      // the tick: 5 ms per step from 20 s, shifted
      const std::int64_t tick_ms = 20'000 + 5 * k + tick_offset_ms.load();
      s.tick = static_cast<std::uint32_t>(tick_ms);
      if (glitch.exchange(false)) {
        LowState g = s;
        g.tick = static_cast<std::uint32_t>(tick_ms + 1'000'000);
        glitch_tick = g.tick;
        scenebot::robot::seal(g);
        low_state_.publish(g);
      } else {
        scenebot::robot::seal(s);
        low_state_.publish(s);
      }
      last_tick = s.tick;
      if (k % 20 == 0) {
        od.stamp_ns = static_cast<std::uint64_t>(tick_ms) * kMs;
        odometry_.publish(od);
      }
      if (k % 4 == 0) {
        ref.stamp_ns = static_cast<std::uint64_t>(static_cast<std::int64_t>(wall_ns()) + reference_offset_ns.load());
        ++ref.frame_index;
        reference_.publish(ref);
      }
      ++steps;
      next += 5ms;
      std::this_thread::sleep_until(next);
    }
  }
  st::Publisher<LowState> low_state_;
  st::Publisher<msg::Odometry> odometry_;
  st::Publisher<msg::ReferenceFrame> reference_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

// Every root state from fusion: its stamp and how far it is from where the odometry says the robot is.
struct RootLog {
  std::mutex mutex;
  std::vector<std::uint64_t> stamps;
  double worst_offset_m = 0;
  void on(const msg::RootState& r) {
    const double d = std::sqrt(r.position_w[0] * r.position_w[0] + r.position_w[1] * r.position_w[1] +
                               (r.position_w[2] - kStandZ) * (r.position_w[2] - kStandZ));
    std::lock_guard lock(mutex);
    stamps.push_back(r.stamp_ns);
    if (!(d <= worst_offset_m)) worst_offset_m = std::isfinite(d) ? d : 1e9;
  }
  std::size_t size() {
    std::lock_guard lock(mutex);
    return stamps.size();
  }
  // stamps from index `from` on
  std::vector<std::uint64_t> since(std::size_t from) {
    std::lock_guard lock(mutex);
    return {stamps.begin() + static_cast<std::ptrdiff_t>(std::min(from, stamps.size())), stamps.end()};
  }
};

// Of `stamps`: how many lie in [lo, hi) ms, and how many of the old clock (>= old_lo ms) arrived after
// the first one in [lo, hi).
struct ClockSplit {
  long on_new_clock = 0, old_after_new = 0;
};
ClockSplit split(const std::vector<std::uint64_t>& stamps, std::uint64_t lo_ms, std::uint64_t hi_ms) {
  ClockSplit c;
  bool seen_new = false;
  for (auto s : stamps) {
    const bool is_new = s >= lo_ms * kMs && s < hi_ms * kMs;
    c.on_new_clock += is_new;
    if (seen_new && !is_new) ++c.old_after_new;
    seen_new = seen_new || is_new;
  }
  return c;
}

}  // namespace

TEST(ClockJumps, FusionFollowsTheNewClockPolicyIgnoresReferenceStampsCommandsStaySafe) {
  const fs::path policy = fs::path(SCENEBOT_SOURCE_DIR) / "trainer/policies/stand/policy.safetensors";
  ASSERT_TRUE(fs::exists(policy)) << policy;
  const std::string domain = std::to_string(test_domain(91));
  st::TransportConfig config;
  config.domain_id = test_domain(91);
  auto participant = st::Participant::create(config, st::FaultPlan{});
  LowCmdAudit audit;
  RootLog roots;
  std::atomic<long> targets{0};
  st::Subscriber<LowCmd> lowcmd(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                                [&](const LowCmd& c) { audit.on(c); });
  st::Subscriber<msg::RootState> root(*participant, scenebot::topics::kRootState, st::Qos::sensor(),
                                      [&](const msg::RootState& r) { roots.on(r); });
  st::Subscriber<msg::JointTargets> target_sub(*participant, scenebot::topics::kJointTargets, st::Qos::sensor(),
                                               [&](const msg::JointTargets&) { ++targets; });
  st::Publisher<msg::EStop> arm(*participant, scenebot::topics::kArm, st::Qos::command(8));
  FakeRobot fake(*participant);

  const std::vector<std::string> common{"--dds", "cyclonedds", "--domain", domain};
  auto args = [&](std::vector<std::string> head, std::vector<std::string> tail = {}) {
    head.insert(head.end(), common.begin(), common.end());
    head.insert(head.end(), tail.begin(), tail.end());
    return head;
  };
  Process robot(args({exe("scenebot-robot")}, {"--arm", "--auto-active", "--seconds", "120"}));
  Process fusion(args({exe("scenebot-fusion")}));
  Process policy_proc(args({exe("scenebot-policy"), policy.string()}));
  auto report = [&] {
    return "lowcmd kinds:\n" + audit.history() + "robot:\n" + robot.output() + "fusion:\n" + fusion.output() +
           "policy:\n" + policy_proc.output();
  };
  ASSERT_TRUE(robot.wait_for_output("scenebot-robot: running", 30s)) << report();
  ASSERT_TRUE(fusion.wait_for_output("scenebot-fusion: dds", 30s)) << report();
  ASSERT_TRUE(policy_proc.wait_for_output("scenebot-policy: ", 30s)) << report();
  ASSERT_TRUE(fake.matched()) << "robot and fusion read rt/lowstate, fusion the odometry, the policy the reference\n"
                              << report();
  ASSERT_TRUE(arm.wait_for_subscribers(1, 10s));
  fake.start();
  // the loop runs: root states, targets, the bridge ACTIVE on the policy's targets
  ASSERT_TRUE(wait_for([&] { return audit.kind() == Kind::kOther; }, 30s)) << "never ACTIVE\n" << report();
  ASSERT_GT(roots.size(), 0u);
  std::this_thread::sleep_for(1s);

  // 1. the tick goes back 10 s (the robot's computer restarted its clock)
  const std::uint64_t before_back = fake.last_tick;
  std::size_t mark = roots.size();
  fake.tick_offset_ms -= 10'000;
  std::this_thread::sleep_for(2s);
  const ClockSplit back = split(roots.since(mark), before_back - 10'000, before_back - 5'000);

  // 2. the tick jumps 100 s ahead and stays there (re-synced)
  const std::uint64_t before_ahead = fake.last_tick;
  mark = roots.size();
  fake.tick_offset_ms += 100'000;
  std::this_thread::sleep_for(2s);
  const ClockSplit ahead = split(roots.since(mark), before_ahead + 99'000, before_ahead + 110'000);

  // 3. one LowState 1000 s ahead between normal ones (a glitch)
  const std::uint64_t before_glitch = fake.last_tick;
  mark = roots.size();
  fake.glitch = true;
  std::this_thread::sleep_for(2s);
  const auto after_glitch = roots.since(mark);
  const ClockSplit glitch = split(after_glitch, before_glitch, before_glitch + 10'000);
  const long at_glitch = std::count_if(after_glitch.begin(), after_glitch.end(),
                                       [&](std::uint64_t s) { return s >= std::uint64_t{fake.glitch_tick} * kMs; });

  // 4. the reference's stamps jump 1000 s ahead, then back to zero: the policy keeps stepping. The
  //    bridge may have damped above (no targets while fusion waited for the new clock's first pose):
  //    the operator re-arms first.
  arm.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "clock_jump_test", 0));
  const bool rearmed = wait_for([&] { return audit.kind() == Kind::kOther; }, 15s);
  long targets_ahead = 0, targets_zero = 0;
  {
    const long t0 = targets;
    fake.reference_offset_ns = 1'000'000'000'000;
    std::this_thread::sleep_for(1s);
    const long t1 = targets;
    fake.reference_offset_ns = -static_cast<std::int64_t>(wall_ns());
    std::this_thread::sleep_for(1s);
    targets_ahead = t1 - t0;
    targets_zero = targets - t1;
  }

  policy_proc.kill_now(SIGINT);
  const int policy_rc = policy_proc.wait(20s);
  fusion.kill_now(SIGINT);
  const int fusion_rc = fusion.wait(20s);
  robot.kill_now(SIGINT);
  const int robot_rc = robot.wait(20s);
  SCOPED_TRACE(report());
  std::printf(
      "tick back 10 s: %ld root states on the new clock, %ld old after the first new; ahead 100 s: %ld new, %ld old "
      "after; "
      "glitch: %ld on the normal clock after it, %ld stamped at or past the glitch; worst root-state offset %.3f m; "
      "targets with the reference 1000 s ahead %ld, at zero %ld; fusion saw %ld clock jumps; lowcmd %ld, unsafe %ld\n",
      back.on_new_clock, back.old_after_new, ahead.on_new_clock, ahead.old_after_new, glitch.on_new_clock, at_glitch,
      roots.worst_offset_m, targets_ahead, targets_zero, number_after(fusion.output(), "clock jumps "),
      audit.received(), audit.unsafe());
  EXPECT_GT(back.on_new_clock, 100) << "fusion resumes on the clock that went back";
  EXPECT_EQ(back.old_after_new, 0) << "no root state from the old clock once the new one is followed";
  EXPECT_GT(ahead.on_new_clock, 100) << "fusion resumes on the clock that jumped ahead";
  EXPECT_EQ(ahead.old_after_new, 0);
  EXPECT_GT(glitch.on_new_clock, 100) << "fusion goes on after a single glitched tick";
  EXPECT_EQ(at_glitch, 0) << "no root state at the glitched stamp";
  EXPECT_LT(roots.worst_offset_m, 0.05) << "no root state extrapolated across a jump";
  EXPECT_GE(number_after(fusion.output(), "clock jumps "), 4);
  EXPECT_TRUE(rearmed);
  EXPECT_GT(targets_ahead, 10);
  EXPECT_GT(targets_zero, 10);
  EXPECT_EQ(audit.unsafe(), 0) << audit.first_unsafe();
  EXPECT_GT(audit.received(), 2000);
  EXPECT_GT(audit.count(Kind::kOther), 500);
  for (const auto& c : damping_causes(robot.output())) {
    EXPECT_TRUE(c == "target timeout" || c == "lowstate lost" || c == "operator")
        << "the bridge damped for '" << c << "'";
  }
  EXPECT_EQ(policy_rc, 0);
  EXPECT_EQ(fusion_rc, 0);
  EXPECT_EQ(robot_rc, 0);
}
