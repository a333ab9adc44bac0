// Kill and restart every service mid-run: the deployment loop of tests/e2e (scenebot-sim with its
// LiDAR on the band, scenebot-robot, -odometry, -fusion, -reference, -policy) under scenebot-launch,
// over loopback DDS. Each service in turn is SIGKILLed by the pid its heartbeat gives; a recovery is
// counted when the launcher has restarted it (a heartbeat with a new pid) and its output flows again
// (a count of fresh samples on its topic). After the sim's restart its clock starts over: the
// odometry and fusion must follow it (samples stamped on the new clock). Then the operator re-arms
// and the loop is ACTIVE again. Every LowCmd of the run is audited (LowCmdAudit); the launcher
// reports exactly one restart per service (none crashed because another did) and exits 0.
#include <signal.h>

#include <filesystem>
#include <fstream>

#include "fault_harness.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/transport/topics.hpp"

using namespace scenebot::faults_test;
namespace rs = scenebot::robot_service;
namespace msg = scenebot::msg;
namespace fs = std::filesystem;
using scenebot::testing::Process;

namespace {

// Heartbeats and a count (and the newest stamp) per output topic.
struct Watch {
  std::mutex mutex;
  std::map<std::string, msg::Health> health;
  std::map<std::string, long> samples;
  std::map<std::string, std::vector<std::uint64_t>> stamps;  // odometry and root state: every stamp

  void on_health(const msg::Health& h) {
    std::lock_guard lock(mutex);
    health[h.service] = h;
  }
  void count(const std::string& topic, std::uint64_t stamp, bool keep_stamp) {
    std::lock_guard lock(mutex);
    ++samples[topic];
    if (keep_stamp) stamps[topic].push_back(stamp);
  }
  long samples_of(const std::string& topic) {
    std::lock_guard lock(mutex);
    return samples[topic];
  }
  std::uint32_t pid_of(const std::string& service) {
    std::lock_guard lock(mutex);
    const auto it = health.find(service);
    return it == health.end() || it->second.state == 4 ? 0 : it->second.pid;
  }
  std::string robot_state() {
    std::lock_guard lock(mutex);
    const auto it = health.find("robot");
    return it == health.end() ? "" : it->second.detail.substr(0, it->second.detail.find_first_of(" ;"));
  }
  // stamps of `topic` that arrived after index `from` and lie below `below_ns`
  long stamps_below(const std::string& topic, std::size_t from, std::uint64_t below_ns) {
    std::lock_guard lock(mutex);
    const auto& v = stamps[topic];
    long n = 0;
    for (std::size_t i = from; i < v.size(); ++i) n += v[i] < below_ns;
    return n;
  }
  std::size_t stamp_count(const std::string& topic) {
    std::lock_guard lock(mutex);
    return stamps[topic].size();
  }
  std::uint64_t last_stamp(const std::string& topic) {
    std::lock_guard lock(mutex);
    const auto& v = stamps[topic];
    return v.empty() ? 0 : v.back();
  }
};

struct Service {
  const char* name;
  const char* topic;  // what it publishes that the loop needs
};

}  // namespace

TEST(Restarts, LauncherRestartsEveryKilledServiceAndSamplesFlowAgain) {
  const fs::path source(SCENEBOT_SOURCE_DIR);
  const fs::path policy = source / "trainer/policies/stand/policy.safetensors";
  ASSERT_TRUE(fs::exists(policy)) << policy;
  char tmpl[] = "/tmp/scenebot_restarts_XXXXXX";
  const fs::path dir(mkdtemp(tmpl));
  const int domain = test_domain(92);
  {
    std::ofstream f(dir / "loop.yaml");
    f << "name: restarts\ntransport: {domain_id: " << domain << "}\nservices:\n"
      << "  - {name: sim, command: [scenebot-sim, --band]}\n"
      << "  - {name: robot, command: [scenebot-robot, --arm, --auto-active]}\n"
      << "  - {name: odometry, command: [scenebot-odometry, --config, "
      << (source / "services/odometry/config/odometry_sim.yaml").string() << "]}\n"
      << "  - {name: fusion, command: [scenebot-fusion]}\n"
      << "  - {name: reference, command: [scenebot-reference, " << (source / "deploy/motions/stand.csv").string()
      << ", --fps, '30']}\n"
      << "  - {name: policy, command: [scenebot-policy, " << policy.string() << "]}\n";
  }
  st::TransportConfig t;
  t.domain_id = domain;
  auto participant = st::Participant::create(t, st::FaultPlan{});
  Watch w;
  LowCmdAudit audit;
  st::Subscriber<msg::Health> health(*participant, scenebot::topics::kHealth, st::Qos::command(16),
                                     [&](const msg::Health& h) { w.on_health(h); });
  st::Subscriber<LowCmd> lowcmd(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(), [&](const LowCmd& c) {
    audit.on(c);
    w.count(scenebot::topics::kLowCmd, 0, false);
  });
  st::Subscriber<unitree_hg::msg::LowState> lowstate(
      *participant, scenebot::topics::kLowState, st::Qos::sensor(),
      [&](const unitree_hg::msg::LowState& s) { w.count(scenebot::topics::kLowState, s.tick, false); });
  st::Subscriber<msg::Odometry> odometry(
      *participant, scenebot::topics::kOdometry, st::Qos::sensor(),
      [&](const msg::Odometry& o) { w.count(scenebot::topics::kOdometry, o.stamp_ns, true); });
  st::Subscriber<msg::RootState> root(
      *participant, scenebot::topics::kRootState, st::Qos::sensor(),
      [&](const msg::RootState& r) { w.count(scenebot::topics::kRootState, r.stamp_ns, true); });
  st::Subscriber<msg::ReferenceFrame> reference(
      *participant, scenebot::topics::kReference, st::Qos::sensor(),
      [&](const msg::ReferenceFrame&) { w.count(scenebot::topics::kReference, 0, false); });
  st::Subscriber<msg::JointTargets> targets(
      *participant, scenebot::topics::kJointTargets, st::Qos::sensor(),
      [&](const msg::JointTargets&) { w.count(scenebot::topics::kJointTargets, 0, false); });
  st::Publisher<msg::EStop> arm(*participant, scenebot::topics::kArm, st::Qos::command(8));

  Process launch({exe("scenebot-launch"), (dir / "loop.yaml").string(), "--log-dir", (dir / "logs").string()});
  // a failed assertion must not leave the services running: the launcher stops them on SIGTERM
  // (a SIGKILLed launcher would orphan them)
  bool launch_stopped = false;
  struct StopAtExit {
    std::function<void()> f;
    ~StopAtExit() { f(); }
  } stop_at_exit{[&] {
    if (!launch_stopped) {
      launch.kill_now(SIGTERM);
      launch.wait(60s);
    }
  }};
  const auto logs = [&] {
    std::string text = "lowcmd kinds:\n" + audit.history() + launch.output();
    for (const char* s : {"sim", "robot", "odometry", "fusion", "reference", "policy"}) {
      std::ifstream in(dir / "logs" / (std::string(s) + ".log"));
      text += std::string("\n--- ") + s + ".log\n" +
              std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    return text;
  };
  // ACTIVE again after a kill tripped the bridge: the operator arms (RAMP, HOLD: the robot stands
  // still, which a restarted odometry needs to start) until the policy drives it
  const auto arm_until_active = [&] {
    for (int attempt = 0; attempt < 12; ++attempt) {
      if (w.robot_state() == "ACTIVE") return true;
      if (w.robot_state() == "DAMPING" || w.robot_state() == "ZERO_TORQUE") {
        arm.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "restart_test", 0));
      }
      if (wait_for([&] { return w.robot_state() == "ACTIVE"; }, 10s)) return true;
    }
    return false;
  };
  // up: the loop drives the robot (six services starting at once may starve the bridge's first ramp)
  ASSERT_TRUE(arm_until_active()) << "robot: " << w.robot_state() << "\n" << logs();

  const std::vector<Service> services{
      {"policy", scenebot::topics::kJointTargets}, {"reference", scenebot::topics::kReference},
      {"fusion", scenebot::topics::kRootState},    {"odometry", scenebot::topics::kOdometry},
      {"robot", scenebot::topics::kLowCmd},        {"sim", scenebot::topics::kLowState}};
  int recoveries = 0;
  std::uint64_t odometry_before_sim = 0, root_before_sim = 0;
  std::size_t odometry_mark = 0, root_mark = 0;
  for (const auto& s : services) {
    // each kill lands mid-run: the loop driving the robot
    ASSERT_TRUE(arm_until_active()) << "not ACTIVE before killing " << s.name << "\n" << logs();
    const std::uint32_t old_pid = w.pid_of(s.name);
    ASSERT_GT(old_pid, 0u) << "no heartbeat from " << s.name << "\n" << logs();
    if (std::string(s.name) == "sim") {
      odometry_before_sim = w.last_stamp(scenebot::topics::kOdometry);
      root_before_sim = w.last_stamp(scenebot::topics::kRootState);
      odometry_mark = w.stamp_count(scenebot::topics::kOdometry);
      root_mark = w.stamp_count(scenebot::topics::kRootState);
    }
    ASSERT_EQ(::kill(static_cast<pid_t>(old_pid), SIGKILL), 0) << s.name;
    ASSERT_TRUE(wait_for(
        [&] {
          const auto p = w.pid_of(s.name);
          return p != 0 && p != old_pid;
        },
        60s))
        << s.name << " not restarted\n"
        << logs();
    const long base = w.samples_of(s.topic);
    ASSERT_TRUE(wait_for([&] { return w.samples_of(s.topic) >= base + 20; }, 60s))
        << s.name << " restarted but nothing on " << s.topic << "\n"
        << logs();
    ++recoveries;
    std::printf("%s: killed pid %u, back as pid %u, %s flowing again\n", s.name, old_pid, w.pid_of(s.name), s.topic);
    std::fflush(stdout);
  }
  // the sim's clock started over and the bridge damped ("lowstate lost"): the operator arms, the robot
  // holds still, the odometry and fusion follow the new clock (stamps below the old clock's last),
  // and the policy drives the robot again
  arm.publish(rs::make_operator_command(rs::OperatorCommand::kArm, "restart_test", 0));
  const bool odometry_new_clock = wait_for(
      [&] { return w.stamps_below(scenebot::topics::kOdometry, odometry_mark, odometry_before_sim) >= 20; }, 60s);
  const bool root_new_clock =
      wait_for([&] { return w.stamps_below(scenebot::topics::kRootState, root_mark, root_before_sim) >= 200; }, 30s);
  const bool active_again = arm_until_active();

  launch.kill_now(SIGTERM);
  const int launch_rc = launch.wait(60s);
  launch_stopped = true;
  SCOPED_TRACE(logs());
  std::map<std::string, long> restarts;
  for (const auto& s : services) {
    restarts[s.name] = number_after(launch.output(), std::string("scenebot-launch: ") + s.name + ": exit 0, ");
  }
  std::printf(
      "recoveries %d of %zu; odometry on the sim's new clock %s, root state %s; ACTIVE after re-arming %s; "
      "lowcmd %ld, unsafe %ld; restarts:",
      recoveries, services.size(), odometry_new_clock ? "yes" : "NO", root_new_clock ? "yes" : "NO",
      active_again ? "yes" : "NO", audit.received(), audit.unsafe());
  for (const auto& [name, n] : restarts) std::printf(" %s %ld", name.c_str(), n);
  std::printf("\n");
  EXPECT_EQ(recoveries, 6);
  EXPECT_TRUE(odometry_new_clock) << "the odometry did not follow the restarted sim's clock";
  EXPECT_TRUE(root_new_clock) << "fusion did not follow the restarted sim's clock";
  EXPECT_TRUE(active_again) << "robot: " << w.robot_state();
  for (const auto& [name, n] : restarts)
    EXPECT_EQ(n, 1) << name << ": exactly the restart this test caused, and a clean exit";
  EXPECT_EQ(launch_rc, 0);
  EXPECT_EQ(audit.unsafe(), 0) << audit.first_unsafe();
  EXPECT_GT(audit.received(), 5000);
  fs::remove_all(dir);
}
