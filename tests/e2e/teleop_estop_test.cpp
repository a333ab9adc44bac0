// The operator's e-stop end to end (issue #23): the deployment loop (scenebot-sim on its elastic band,
// scenebot-robot --arm --auto-active, odometry, fusion, reference, the committed standing policy)
// under scenebot-launch from a launch file that says `transport: {domain_id: 0}`, the launcher given
// --domain D --dds V (the flag wins); `scenebot teleop` processes driven through their standard
// input (the same key function as a terminal). The test records every rt/lowcmd and measures:
//  1. a teleop on the wrong domain (D+1): it says "no robot bridge on domain D+1 (vendor V)", its
//     e-stop is NOT CONFIRMED and re-sent, it exits 3, and the bridge never damps (nothing claimed);
//  2. key `x` on a matched teleop to the first damping command (kp 0, kd 8) on rt/lowcmd: goal 50 ms,
//     asserted < 500 ms (a loaded 2-core machine), printed; the teleop's own confirmation printed;
//  3. `z`, `a`: clear and arm confirmed by the bridge's heartbeat, armed again (HOLD or ACTIVE: the
//     e-stop needs an armed robot, not a stepping policy);
//  4. a freshly started teleop whose first key is `x`: start to damping (discovery + match), printed.
// SCENEBOT_TEST_DDS picks the services' and teleops' vendor; SCENEBOT_TEST_SECURITY=1 runs everything
// but this test's recorder under DDS-Security (a CA made for the two domains).
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <thread>

#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace st = scenebot::transport;
namespace g1 = scenebot::robot::g1;
using Clock = std::chrono::steady_clock;
using scenebot::testing::Process;

namespace {

int test_domain() { return scenebot::testing::test_domain(140); }
using scenebot::testing::test_security;
using scenebot::testing::test_vendor;
std::string bin(const std::string& name) { return scenebot::testing::service_bin(name); }
double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// Every rt/lowcmd: the first damping command after `since`.
struct Recorder {
  std::mutex mutex;
  long lowcmds = 0, damping = 0;
  Clock::time_point since = Clock::time_point::max();
  std::optional<Clock::time_point> first_damping;

  void on_lowcmd(const unitree_hg::msg::LowCmd& c) {
    const auto now = Clock::now();
    bool is_damping = true;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) is_damping = is_damping && c.motor_cmd[j].kp == 0.0f && c.motor_cmd[j].kd == 8.0f;
    std::lock_guard lock(mutex);
    ++lowcmds;
    if (!is_damping) return;
    ++damping;
    if (!first_damping && now >= since) first_damping = now;
  }
  void arm_from(Clock::time_point t) {
    std::lock_guard lock(mutex);
    since = t;
    first_damping.reset();
  }
  std::optional<Clock::time_point> damped() {
    std::lock_guard lock(mutex);
    return first_damping;
  }
  long damping_count() {
    std::lock_guard lock(mutex);
    return damping;
  }
};

// Reads a process's output until one of `texts` appears at or after `from`; returns its position or npos.
std::size_t wait_any(Process& p, const std::vector<std::string>& texts, std::size_t from, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (true) {
    for (const auto& text : texts) {
      const std::size_t at = p.output().find(text, from);
      if (at != std::string::npos) return at;
    }
    if (Clock::now() >= until) return std::string::npos;
    p.wait_for_output("\n__never__", 5ms);
  }
}
std::size_t wait_text(Process& p, const std::string& text, std::size_t from, std::chrono::milliseconds timeout) {
  return wait_any(p, {text}, from, timeout);
}

}  // namespace

TEST(TeleopEStop, KeyToDampingOnLowCmdConfirmedAndWrongDomainReported) {
  const fs::path source(SCENEBOT_SOURCE_DIR);
  const int domain = test_domain(), wrong = domain + 1;
  const std::string vendor = test_vendor();
  char tmpl[] = "/tmp/scenebot_teleop_e2e_XXXXXX";
  const fs::path dir(mkdtemp(tmpl));
  if (test_security()) {
    const std::string cmd = "bash '" + (source / "scripts/security/make_ca.sh").string() + "' '" + (dir / "ca").string() +
                            "' --domain " + std::to_string(domain) + " --domain " + std::to_string(wrong) + " > '" +
                            (dir / "make_ca.log").string() + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "make_ca.sh failed, see " << (dir / "make_ca.log");
    setenv("SCENEBOT_SECURITY_DIR", (dir / "ca").c_str(), 1);  // for the launcher and the teleops, not this recorder
  }
  unsetenv("SCENEBOT_DOMAIN");
  unsetenv("SCENEBOT_DDS");
  {
    // the operator's launch file says domain 0; the launcher's --domain wins (issue #23)
    std::ofstream f(dir / "loop.yaml");
    f << "name: teleop_e2e\ntransport: {domain_id: 0}\nservices:\n"
      << "  - {name: sim, command: [scenebot-sim, --band]}\n"
      << "  - {name: robot, command: [scenebot-robot, --arm, --auto-active]}\n"
      << "  - {name: odometry, command: [scenebot-odometry, --config, " << (source / "services/odometry/config/odometry_sim.yaml").string() << "]}\n"
      << "  - {name: fusion, command: [scenebot-fusion]}\n"
      << "  - {name: reference, command: [scenebot-reference, " << (source / "deploy/motions/stand.csv").string() << ", --fps, '30']}\n"
      << "  - {name: policy, command: [scenebot-policy, " << (source / "trainer/policies/stand/policy.safetensors").string() << "]}\n";
  }
  // the recorder: open (Unitree's topics stay open under DDS-Security), Cyclone DDS
  st::TransportConfig t;
  t.domain_id = domain;
  auto participant = st::Participant::create(t);
  Recorder rec;
  st::Subscriber<unitree_hg::msg::LowCmd> lowcmd(*participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                                                 [&](const unitree_hg::msg::LowCmd& c) { rec.on_lowcmd(c); });

  Process launch({bin("scenebot-launch"), (dir / "loop.yaml").string(), "--domain", std::to_string(domain), "--dds", vendor,
                  "--log-dir", (dir / "logs").string()});
  const auto logs = [&] {
    std::string text = "--- launcher\n" + launch.output();
    for (const char* s : {"sim", "robot", "policy"}) {
      std::ifstream in(dir / "logs" / (std::string(s) + ".log"));
      text += std::string("\n--- ") + s + ".log\n" + std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    return text;
  };
  ASSERT_NE(wait_text(launch, "domain " + std::to_string(domain) + " (--domain)", 0, 20s), std::string::npos) << logs();
  const std::vector<std::string> teleop = {bin("scenebot"), "teleop", "--dds", vendor};
  const auto with_domain = [&](int d) {
    auto argv = teleop;
    argv.insert(argv.end(), {"--domain", std::to_string(d)});
    return argv;
  };

  // 0. a teleop on the right domain watches the bridge come up: matched, then ACTIVE under the policy
  const auto monitor_started = Clock::now();
  Process monitor(with_domain(domain), /*stdin_pipe=*/true);
  const std::string bridge_on = "robot bridge on domain " + std::to_string(domain) + ": ";
  ASSERT_NE(wait_text(monitor, bridge_on, 0, 90s), std::string::npos) << monitor.output() << logs();
  const double monitor_matched_ms = ms(Clock::now() - monitor_started);
  // armed: ACTIVE under the policy, or HOLD while the policy is not (yet) stepping; either is a robot
  // that is not damped, which is all an e-stop needs
  // (after a re-arm the bridge still names its last fault; armed means the e-stop is clear)
  const std::vector<std::string> armed = {bridge_on + "ACTIVE, fault ", bridge_on + "HOLD, fault "};
  ASSERT_NE(wait_any(monitor, armed, 0, 90s), std::string::npos) << monitor.output() << logs();
  std::this_thread::sleep_for(1s);  // past the first policy steps, if it steps
  const auto state_now = [&] {
    const std::string& out = monitor.output();
    const std::size_t at = out.rfind(bridge_on);
    return at == std::string::npos ? std::string() : out.substr(at + bridge_on.size(), out.find(',', at) - at - bridge_on.size());
  };
  std::printf("the bridge is %s before the e-stop\n", state_now().c_str());

  // 1. the wrong domain: reported, not confirmed, and the robot is not stopped
  {
    const long damping_before = rec.damping_count();
    Process lost(with_domain(wrong), /*stdin_pipe=*/true);
    ASSERT_NE(wait_text(lost, "scenebot teleop (dds", 0, 30s), std::string::npos) << lost.output();
    lost.write_stdin("x");
    const std::string nobody = "no robot bridge on domain " + std::to_string(wrong) + " (vendor " + vendor + ")";
    EXPECT_NE(wait_text(lost, "E-STOP NOT CONFIRMED after", 0, 10s), std::string::npos) << lost.output();
    EXPECT_NE(lost.output().find("E-STOP sent; " + nobody), std::string::npos) << lost.output();
    EXPECT_NE(lost.output().find("(" + nobody + "): re-sent"), std::string::npos) << lost.output();
    std::this_thread::sleep_for(500ms);
    lost.write_stdin("q");
    EXPECT_EQ(lost.wait(30s), 3) << "an unconfirmed e-stop: exit code 3\n" << lost.output();
    EXPECT_EQ(lost.output().find("confirmed by the robot bridge"), std::string::npos) << lost.output();
    EXPECT_EQ(rec.damping_count(), damping_before) << "an e-stop on another domain reached the bridge?";
    EXPECT_EQ(monitor.output().find("DAMPING"), std::string::npos) << monitor.output();
    std::printf("wrong domain %d: the teleop reported \"%s\", e-stop NOT CONFIRMED, exit 3; the bridge stayed %s\n", wrong,
                nobody.c_str(), state_now().c_str());
  }

  // 2. key x on the matched teleop -> the first damping command on rt/lowcmd
  std::size_t mark = monitor.output().size();
  const auto key_at = Clock::now();
  rec.arm_from(key_at);
  ASSERT_TRUE(monitor.write_stdin("x"));
  ASSERT_TRUE(st::detail::wait_until([&] { return rec.damped().has_value(); }, 5s)) << monitor.output() << logs();
  const double key_to_damping_ms = ms(*rec.damped() - key_at);
  const std::size_t confirmed = wait_text(monitor, "E-STOP confirmed by the robot bridge in ", mark, 5s);
  ASSERT_NE(confirmed, std::string::npos) << monitor.output();
  const double confirm_ms = std::atof(monitor.output().c_str() + confirmed + 40);
  EXPECT_NE(wait_text(monitor, bridge_on + "DAMPING, fault e-stop, e-stop ENGAGED", mark, 5s), std::string::npos) << monitor.output();
  std::printf("e-stop (%s%s): key to the first damping command on rt/lowcmd %.1f ms (goal 50 ms); the teleop saw it confirmed after %.1f ms\n",
              vendor.c_str(), test_security() ? ", DDS-Security" : "", key_to_damping_ms, confirm_ms);
  EXPECT_LT(key_to_damping_ms, 500.0) << "goal 50 ms; 500 ms is the bound on a loaded machine";

  // 3. clear and arm, each confirmed by the heartbeat; back to ACTIVE (the band holds the robot)
  mark = monitor.output().size();
  monitor.write_stdin("z");
  EXPECT_NE(wait_text(monitor, "E-STOP CLEAR confirmed by the robot bridge", mark, 5s), std::string::npos) << monitor.output();
  monitor.write_stdin("a");
  EXPECT_NE(wait_text(monitor, "ARM confirmed by the robot bridge", mark, 5s), std::string::npos) << monitor.output() << logs();
  ASSERT_NE(wait_any(monitor, armed, mark, 30s), std::string::npos) << monitor.output() << logs();
  std::this_thread::sleep_for(500ms);

  // 4. a fresh teleop whose first key is x: start to damping (discovery, match, re-sends)
  {
    const auto started = Clock::now();
    rec.arm_from(started);
    Process fresh(with_domain(domain), /*stdin_pipe=*/true);
    fresh.write_stdin("x");
    ASSERT_TRUE(st::detail::wait_until([&] { return rec.damped().has_value(); }, 20s)) << fresh.output() << logs();
    const double start_to_damping_ms = ms(*rec.damped() - started);
    EXPECT_NE(wait_text(fresh, "E-STOP confirmed by the robot bridge", 0, 10s), std::string::npos) << fresh.output();
    const std::size_t matched = wait_text(fresh, "robot bridge matched ", 0, 5s);
    const double fresh_matched_ms = matched == std::string::npos ? -1 : std::atof(fresh.output().c_str() + matched + 21);
    std::printf("fresh teleop (%s%s): started to the first damping command %.0f ms; bridge matched %.0f ms after the session "
                "started (the monitor teleop: %.0f ms from its start, the bridge up for a while then)\n",
                vendor.c_str(), test_security() ? ", DDS-Security" : "", start_to_damping_ms, fresh_matched_ms, monitor_matched_ms);
    std::printf("fresh teleop's output:\n%s\n", fresh.output().c_str());
    EXPECT_LT(start_to_damping_ms, 10000.0);
    fresh.write_stdin("q");
    EXPECT_EQ(fresh.wait(30s), 0) << fresh.output();
  }
  monitor.write_stdin("q");
  EXPECT_EQ(monitor.wait(30s), 0) << monitor.output();
  launch.kill_now(SIGTERM);
  const int launch_rc = launch.wait(30s);
  EXPECT_NE(launch_rc, -9) << "the launcher did not stop in 30 s\n" << logs();
  std::printf("launcher exit %d (1: a service it gave up on)\n", launch_rc);
  unsetenv("SCENEBOT_SECURITY_DIR");
  fs::remove_all(dir);
}
