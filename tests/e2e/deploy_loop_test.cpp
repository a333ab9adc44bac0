// The deployment loop end to end over loopback DDS, started by scenebot-launch from a launch file:
// scenebot-sim (the robot, with its head LiDAR) + scenebot-robot (the bridge, safety) +
// scenebot-odometry + scenebot-fusion + scenebot-reference (the standing clip) + scenebot-policy
// (the committed standing policy). Checked on the simulator's ground truth and on rt/lowcmd:
//  - the robot holds the default pose for 10 s under the policy (pelvis within 3 cm);
//  - killing the policy service puts the robot into damping within the watchdog's 60 ms;
//  - the launcher restarts the policy and the operator can re-arm to ACTIVE;
//  - a NaN target never reaches rt/lowcmd.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace st = scenebot::transport;
namespace msg = scenebot::msg;
namespace g1 = scenebot::robot::g1;
using Clock = std::chrono::steady_clock;

namespace {

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 88;
}

std::string bin(const std::string& name) { return scenebot::testing::bin_dir() + "/../" + name; }

// What the test hears: ground truth, every rt/lowcmd, every service's heartbeat.
struct Observer {
  std::mutex mutex;
  std::optional<msg::GroundTruth> truth;
  long lowcmds = 0, non_finite = 0, bad_crc = 0;
  std::optional<Clock::time_point> first_damping;
  Clock::time_point damping_since{};
  std::map<std::string, msg::Health> health;

  void on_lowcmd(const unitree_hg::msg::LowCmd& c) {
    const auto now = Clock::now();
    std::lock_guard lock(mutex);
    ++lowcmds;
    if (!scenebot::robot::crc_ok(c)) ++bad_crc;
    bool damping = true;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const auto& m = c.motor_cmd[j];
      if (!std::isfinite(m.q) || !std::isfinite(m.kp) || !std::isfinite(m.kd) || !std::isfinite(m.dq) || !std::isfinite(m.tau)) ++non_finite;
      damping = damping && m.kp == 0.0f && m.kd == 8.0f;
    }
    if (damping && !first_damping && now > damping_since) first_damping = now;
  }
  std::string robot_state() {
    std::lock_guard lock(mutex);
    const auto it = health.find("robot");
    return it == health.end() ? "" : it->second.detail.substr(0, it->second.detail.find_first_of(" :,("));
  }
  std::uint32_t pid_of(const std::string& service) {
    std::lock_guard lock(mutex);
    const auto it = health.find(service);
    return it == health.end() ? 0 : it->second.pid;
  }
};

}  // namespace

TEST(DeployLoop, StandsDampsOnPolicyLossReArmsAndNeverSendsNaN) {
  const fs::path source(SCENEBOT_SOURCE_DIR);
  const fs::path policy = source / "trainer/policies/stand/policy.safetensors";
  ASSERT_TRUE(fs::exists(policy)) << policy << ": the committed standing policy is missing";
  char tmpl[] = "/tmp/scenebot_e2e_XXXXXX";
  const fs::path dir(mkdtemp(tmpl));
  const int domain = test_domain();
  {
    std::ofstream f(dir / "loop.yaml");
    f << "name: e2e\ntransport: {domain_id: " << domain << "}\nservices:\n"
      << "  - {name: sim, command: [scenebot-sim]}\n"
      << "  - {name: robot, command: [scenebot-robot, --arm, --auto-active]}\n"
      << "  - {name: odometry, command: [scenebot-odometry, --config, " << (source / "services/odometry/config/odometry_sim.yaml").string() << "]}\n"
      << "  - {name: fusion, command: [scenebot-fusion]}\n"
      << "  - {name: reference, command: [scenebot-reference, " << (source / "deploy/motions/stand.csv").string() << ", --fps, '30']}\n"
      << "  - {name: policy, command: [scenebot-policy, " << policy.string() << "]}\n";
  }
  st::TransportConfig t;
  t.domain_id = domain;
  auto participant = st::Participant::create(t);
  Observer o;
  st::Subscriber<msg::GroundTruth> truth(*participant, scenebot::topics::kGroundTruth, st::Qos::sensor(), [&](const msg::GroundTruth& g) {
    std::lock_guard lock(o.mutex);
    o.truth = g;
  });
  st::Subscriber<unitree_hg::msg::LowCmd> lowcmd(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                                                 [&](const unitree_hg::msg::LowCmd& c) { o.on_lowcmd(c); });
  st::Subscriber<msg::Health> health(*participant, scenebot::topics::kHealth, st::Qos::command(16), [&](const msg::Health& h) {
    std::lock_guard lock(o.mutex);
    o.health[h.service] = h;
  });
  st::Publisher<msg::EStop> arm(*participant, scenebot::topics::kArm, st::Qos::command(8));
  st::Publisher<msg::JointTargets> rogue(*participant, scenebot::topics::kJointTargets, st::Qos::sensor());

  scenebot::testing::Process launch({bin("scenebot-launch"), (dir / "loop.yaml").string(), "--log-dir", (dir / "logs").string()});
  const auto logs = [&] {
    std::string text = launch.output();
    for (const char* s : {"sim", "robot", "odometry", "fusion", "reference", "policy"}) {
      std::ifstream in(dir / "logs" / (std::string(s) + ".log"));
      text += std::string("\n--- ") + s + ".log\n" + std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    return text;
  };

  // 1. up and ACTIVE under the policy
  ASSERT_TRUE(st::detail::wait_until([&] { return o.robot_state() == "ACTIVE"; }, 90s)) << "robot: " << o.robot_state() << "\n" << logs();
  std::this_thread::sleep_for(1s);  // past the first policy steps
  msg::GroundTruth start;
  {
    std::lock_guard lock(o.mutex);
    ASSERT_TRUE(o.truth);
    start = *o.truth;
  }
  // 2. 10 s of standing
  double worst = 0;
  const auto hold_until = Clock::now() + 10s;
  while (Clock::now() < hold_until) {
    {
      std::lock_guard lock(o.mutex);
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(o.truth->root_pos_w[static_cast<std::size_t>(k)] - start.root_pos_w[static_cast<std::size_t>(k)], 2);
      worst = std::max(worst, std::sqrt(d2));
    }
    ASSERT_EQ(o.robot_state(), "ACTIVE") << logs();
    std::this_thread::sleep_for(20ms);
  }
  std::printf("pelvis moved at most %.1f mm in 10 s under the standing policy\n", 1000 * worst);
  EXPECT_LT(worst, 0.03) << "pelvis within 3 cm";

  // 3. the policy service dies: damping within the watchdog (3 control periods = 60 ms)
  const std::uint32_t policy_pid = o.pid_of("policy");
  ASSERT_GT(policy_pid, 0u);
  {
    std::lock_guard lock(o.mutex);
    o.first_damping.reset();
    o.damping_since = Clock::now();
  }
  const auto killed_at = Clock::now();
  ASSERT_EQ(::kill(static_cast<pid_t>(policy_pid), SIGKILL), 0);
  ASSERT_TRUE(st::detail::wait_until([&] {
    std::lock_guard lock(o.mutex);
    return o.first_damping.has_value();
  }, 5s)) << logs();
  const double damping_ms = std::chrono::duration<double, std::milli>(*o.first_damping - killed_at).count();
  std::printf("damping on rt/lowcmd %.1f ms after the policy was killed\n", damping_ms);
  EXPECT_LT(damping_ms, 60.0 + 20.0) << "the watchdog's 60 ms, plus 20 ms for a loaded 2-core machine (as robot.wire)";
  EXPECT_EQ(o.robot_state(), "DAMPING");

  // 4. the launcher restarts the policy; the operator re-arms: RAMP -> HOLD -> ACTIVE again
  ASSERT_TRUE(st::detail::wait_until([&] { return o.pid_of("policy") != 0 && o.pid_of("policy") != policy_pid; }, 20s)) << logs();
  msg::EStop word;
  word.source = "e2e test";
  word.reason = "arm";
  arm.publish(word);
  EXPECT_TRUE(st::detail::wait_until([&] { return o.robot_state() == "ACTIVE"; }, 20s)) << "robot: " << o.robot_state() << "\n" << logs();

  // 5. a NaN target (a rogue or broken policy) damps the robot and never reaches rt/lowcmd
  msg::JointTargets bad;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    bad.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
    bad.kp[j] = static_cast<float>(g1::training_kp(j));
    bad.kd[j] = static_cast<float>(g1::training_kd(j));
  }
  bad.q[3] = std::nanf("");
  for (int i = 0; i < 5; ++i) {
    rogue.publish(bad);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(st::detail::wait_until([&] { return o.robot_state() == "DAMPING"; }, 5s)) << "robot: " << o.robot_state();
  std::this_thread::sleep_for(200ms);
  launch.kill_now(SIGTERM);
  EXPECT_EQ(launch.wait(30s), 0) << logs();
  std::lock_guard lock(o.mutex);
  EXPECT_GT(o.lowcmds, 5000) << "rt/lowcmd samples seen";
  EXPECT_EQ(o.non_finite, 0) << "of " << o.lowcmds << " rt/lowcmd samples";
  EXPECT_EQ(o.bad_crc, 0);
  fs::remove_all(dir);
}
