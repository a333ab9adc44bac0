// Two hosts for real (issue #24): the deployment loop across a veth link between two network
// namespaces (tests/support/netns.hpp), configured only as README's "Running on two machines" tells
// a user. In the "robot" namespace scenebot-sim stands in for the G1's firmware (Cyclone DDS with
// multicast discovery on its interface, as Unitree's SDK) and `scenebot-launch
// deploy/launch/robot.yaml` runs the bridge; in the "laptop" namespace `scenebot-launch
// deploy/launch/laptop.yaml` runs odometry, fusion, reference and policy: the committed files as
// they are, each machine given only its own address (SCENEBOT_INTERFACE). The test is the operator
// on the laptop (it arms the bridge and arms "active" over the link) and a recorder on the robot
// (the sim's ground truth, every LowCmd audited as in the fault tests, every heartbeat).
//
// TwoHosts.LaptopAndRobotStandTenSeconds: released from the sim's elastic band, the standing policy
// holds the robot 10 s (pelvis height within 3 cm, 6 cm horizontally, as e2e.DeployLoop), the
// bridge ACTIVE throughout, every LowCmd safe. SCENEBOT_TEST_DDS: the vendor of both launch files'
// services; SCENEBOT_TEST_SECURITY=1: DDS-Security on rt/scenebot/* for every service.
//
// TwoHosts.DelayedLinkKeepsDriving: the same with rt/scenebot/* delayed 10 ms each way (SCENEBOT_FAULTS).
//
// TwoHosts.LinkFaultsDampOrKeepDriving (on the band, so a damped robot stays up and can be re-armed):
// 1 % and 5 % loss both ways on the laptop's link (nftables), 10 s each: ACTIVE, or damped "target
// timeout" only (no fresh target for 60 ms), then re-armed; the robot's LiDAR scans reach the
// laptop undamaged, none lost at 1 %; the link down 200 ms, then 2 s:
// damped "target timeout", still damped after the link is back, ACTIVE again once the operator
// re-arms. Every LowCmd safe throughout.
//
// TwoHosts.LowStateRoundTripAcrossTheLink: the round trip across the veth, without and with 1 % loss
// (below). All skip where network namespaces cannot be made (not root); the loss cases need `nft`.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "faults/fault_harness.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"
#include "support/netns.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace st = scenebot::transport;
namespace msg = scenebot::msg;
namespace ft = scenebot::faults_test;
using scenebot::testing::Hosts;
using scenebot::testing::InNamespace;
using scenebot::testing::Process;
using Clock = std::chrono::steady_clock;

namespace {

int test_domain() { return scenebot::testing::test_domain(99); }
using scenebot::testing::test_security;
using scenebot::testing::test_vendor;
std::string bin(const std::string& name) { return scenebot::testing::service_bin(name); }

std::string file_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string state_of(const msg::Health& h) { return h.detail.substr(0, h.detail.find_first_of(" :;,(")); }

// The two machines, their services, the operator and the recorder.
class Rig {
 public:
  /// `link_env`: more environment for the services of both machines (not the sim): SCENEBOT_FAULTS
  /// on their publishers is the link's delay. `scene`: the sim's (its default: the flat floor).
  explicit Rig(const std::string& tag, std::map<std::string, std::string> link_env = {}, std::string scene = "")
      : source_(SCENEBOT_SOURCE_DIR), dir_(make_dir()), net_(tag, {"laptop", "robot"}, 24), link_env_(std::move(link_env)),
        scene_(std::move(scene)) {}
  ~Rig() {
    // the participants first (their threads live in the namespaces), then the processes, then the hosts
    lidar_.reset();
    arm_.reset();
    targets_.reset();
    health_.reset();
    lowcmd_.reset();
    truth_.reset();
    operator_.reset();
    recorder_.reset();
    // the launchers stop their services (SIGTERM, SIGKILL after 3 s); Hosts kills what is left
    for (auto* p : {&laptop_, &robot_}) {
      if (*p && !stopped_) (*p)->kill_now(SIGTERM);
    }
    for (auto* p : {&laptop_, &robot_}) {
      if (*p && !stopped_) (*p)->wait(15s);
    }
    laptop_.reset();
    robot_.reset();
    sim_.reset();
    std::error_code ec;
    if (!::testing::Test::HasFailure()) fs::remove_all(dir_, ec);
  }

  const Hosts& net() const { return net_; }
  ft::LowCmdAudit& audit() { return audit_; }

  /// Starts everything (security: a CA with the recorder's identity first); false with a message.
  ::testing::AssertionResult start() {
    const int domain = test_domain();
    const std::string vendor = test_vendor();
    const fs::path policy = source_ / "trainer/policies/stand/policy.safetensors";
    if (!fs::exists(policy)) return ::testing::AssertionFailure() << policy << ": the committed standing policy is missing";
    // what README tells a user to set on each machine: its own address (the launch files say multicast)
    std::map<std::string, std::string> laptop_env{{"SCENEBOT_INTERFACE", net_.address("laptop")},
                                                  {"SCENEBOT_DOMAIN", std::to_string(domain)},
                                                  {"SCENEBOT_DDS", vendor},
                                                  {"SCENEBOT_POLICY", policy.string()},
                                                  // the sim's scans carry no motion: no deskew (laptop.yaml's comment)
                                                  {"SCENEBOT_ODOMETRY_CONFIG", (source_ / "services/odometry/config/odometry_sim.yaml").string()}};
    std::map<std::string, std::string> robot_env{{"SCENEBOT_INTERFACE", net_.address("robot")},
                                                 {"SCENEBOT_DOMAIN", std::to_string(domain)},
                                                 {"SCENEBOT_DDS", vendor}};
    for (const auto& [name, value] : link_env_) laptop_env[name] = robot_env[name] = value;
    // the firmware's stand-in: Cyclone DDS, multicast discovery on the robot's interface
    std::map<std::string, std::string> sim_env{{"SCENEBOT_INTERFACE", net_.address("robot")},
                                               {"SCENEBOT_MULTICAST", "1"},
                                               {"SCENEBOT_DOMAIN", std::to_string(domain)},
                                               {"SCENEBOT_DDS", "cyclonedds"}};
    st::TransportConfig laptop_side, robot_side;
    for (auto* t : {&laptop_side, &robot_side}) {
      t->domain_id = domain;
      t->multicast = true;
      t->peers.clear();
    }
    laptop_side.interface_address = net_.address("laptop");
    robot_side.interface_address = net_.address("robot");
    if (test_security()) {
      // the test's own identity: it reads the sim's ground truth and the heartbeats, and arms
      const std::string cmd = "bash '" + (source_ / "scripts/security/make_ca.sh").string() + "' '" + (dir_ / "ca").string() +
                              "' --domain " + std::to_string(domain) + " --identity observer:arm:ground_truth,health,joint_targets,lidar > '" +
                              (dir_ / "make_ca.log").string() + "' 2>&1";
      if (std::system(cmd.c_str()) != 0) return ::testing::AssertionFailure() << "make_ca.sh failed: " << file_text(dir_ / "make_ca.log");
      for (auto* env : {&laptop_env, &robot_env, &sim_env}) (*env)["SCENEBOT_SECURITY_DIR"] = (dir_ / "ca").string();
      for (auto* t : {&laptop_side, &robot_side}) {
        t->security.directory = (dir_ / "ca").string();
        t->security.identity = "observer";
      }
    }
    std::vector<std::string> sim_args{bin("scenebot-sim"), "--band"};
    if (!scene_.empty()) sim_args.insert(sim_args.end(), {"--scene", scene_});
    sim_.emplace(net_.exec("robot", sim_args, sim_env));
    robot_.emplace(net_.exec("robot", {bin("scenebot-launch"), (source_ / "deploy/launch/robot.yaml").string(), "--log-dir",
                                       (dir_ / "robot_logs").string()}, robot_env));
    laptop_.emplace(net_.exec("laptop", {bin("scenebot-launch"), (source_ / "deploy/launch/laptop.yaml").string(), "--log-dir",
                                         (dir_ / "laptop_logs").string()}, laptop_env));
    {
      InNamespace here(net_.ns("robot"));  // the recorder hears the robot's own network: every LowCmd
      recorder_ = st::Participant::create(robot_side);
      truth_.emplace(*recorder_, scenebot::topics::kGroundTruth, st::Qos::sensor(), [this](const msg::GroundTruth& g) {
        std::lock_guard lock(mutex_);
        truth_sample_ = g;
        ++truths_;
      });
      lowcmd_.emplace(*recorder_, scenebot::topics::kLowCmd, st::Qos::sensor(), [this](const unitree_hg::msg::LowCmd& c) { audit_.on(c); });
      targets_.emplace(*recorder_, scenebot::topics::kJointTargets, st::Qos::sensor(), [this](const msg::JointTargets&) {
        const auto now = Clock::now();
        std::lock_guard lock(mutex_);
        if (targets_n_ > 0) max_target_gap_ = std::max(max_target_gap_, now - last_target_);
        last_target_ = now;
        ++targets_n_;
      });
      health_.emplace(*recorder_, scenebot::topics::kHealth, st::Qos::command(16), [this](const msg::Health& h) {
        std::lock_guard lock(mutex_);
        if (h.service == "robot" && (robot_states_.empty() || robot_states_.back() != state_of(h))) robot_states_.push_back(state_of(h));
        health_sample_[h.service] = h;
        ++heartbeats_[h.service];
      });
    }
    {
      InNamespace here(net_.ns("laptop"));  // the operator's arm commands cross the link
      operator_ = st::Participant::create(laptop_side);
      arm_.emplace(*operator_, scenebot::topics::kArm, st::Qos::command(8));
      // the robot's LiDAR scans as the laptop's odometry gets them: lost (sequence gaps) or damaged
      lidar_.emplace(*operator_, scenebot::topics::kLidar, st::Qos::large_sensor(), [this](const msg::PointCloud& c) {
        bool whole = !c.points.empty() && c.points.size() <= 20000;
        for (const auto& p : c.points) {
          whole = whole && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && p.offset_time_s >= 0 && p.offset_time_s < 0.1f;
        }
        std::lock_guard lock(mutex_);
        if (last_cloud_seq_ > 0 && c.seq > last_cloud_seq_ + 1) clouds_.lost += static_cast<long>(c.seq - last_cloud_seq_ - 1);
        last_cloud_seq_ = c.seq;  // the sim numbers its scans from 1
        ++clouds_.received;
        clouds_.damaged += !whole;
        clouds_.min_points = std::min(clouds_.min_points, static_cast<long>(c.points.size()));
        clouds_.max_points = std::max(clouds_.max_points, static_cast<long>(c.points.size()));
      });
    }
    // every service of both machines heard on the robot: the laptop's four across the link
    const bool all = st::detail::wait_until([&] {
      for (const char* s : {"sim", "robot", "odometry", "fusion", "reference", "policy"}) {
        if (heartbeats(s) == 0) return false;
      }
      return true;
    }, 90s);
    if (!all) return ::testing::AssertionFailure() << heard() << "\n" << logs();
    return ::testing::AssertionSuccess();
  }

  long heartbeats(const std::string& service) {
    std::lock_guard lock(mutex_);
    const auto it = heartbeats_.find(service);
    return it == heartbeats_.end() ? 0 : it->second;
  }
  std::string heard() {
    std::lock_guard lock(mutex_);
    std::string text = "heartbeats heard on the robot:";
    for (const auto& [service, n] : heartbeats_) text += " " + service + " " + std::to_string(n);
    return text;
  }
  std::string robot_state() {
    std::lock_guard lock(mutex_);
    const auto it = health_sample_.find("robot");
    return it == health_sample_.end() ? "" : state_of(it->second);
  }
  std::size_t reports() {
    std::lock_guard lock(mutex_);
    return robot_states_.size();
  }
  bool reported_since(const std::string& state, std::size_t from) {
    std::lock_guard lock(mutex_);
    for (std::size_t i = from; i < robot_states_.size(); ++i) {
      if (robot_states_[i] == state) return true;
    }
    return false;
  }
  /// Targets heard on the robot and the longest gap between two, since the last call (ms).
  std::pair<long, double> targets_since_last() {
    std::lock_guard lock(mutex_);
    const std::pair<long, double> out{targets_n_, std::chrono::duration<double, std::milli>(max_target_gap_).count()};
    targets_n_ = 0;
    max_target_gap_ = {};
    return out;
  }
  struct Clouds {
    long received = 0, lost = 0, damaged = 0;
    long min_points = 1L << 40, max_points = 0;
  };
  /// LiDAR scans heard on the laptop since the last call: received, lost (gaps in their sequence
  /// numbers), damaged (no point or more than the 20,000 rays, a non-finite point, a time offset
  /// outside the scan), the fewest and most points in one.
  Clouds clouds_since_last() {
    std::lock_guard lock(mutex_);
    const Clouds out = clouds_;
    clouds_ = {};
    return out;
  }
  std::optional<msg::GroundTruth> truth() {
    std::lock_guard lock(mutex_);
    return truth_sample_;
  }
  long truths() {
    std::lock_guard lock(mutex_);
    return truths_;
  }

  /// The operator arms (ZERO_TORQUE or DAMPING -> RAMP -> HOLD), then allows ACTIVE (HOLD -> ACTIVE on
  /// the policy's targets), each re-sent every 200 ms until the bridge reports the step.
  ::testing::AssertionResult arm_to_active() {
    const auto send = [&](const std::string& what) {
      msg::EStop word;
      word.source = "two hosts test";
      word.reason = what;
      arm_->publish(word);
    };
    const bool held = st::detail::wait_until([&] {
      const std::string s = robot_state();
      if (s == "ZERO_TORQUE" || s == "DAMPING") send("arm");
      std::this_thread::sleep_for(200ms);
      return robot_state() == "HOLD";
    }, 30s);
    if (!held) return ::testing::AssertionFailure() << "arm: robot " << robot_state() << "\n" << logs();
    const bool active = st::detail::wait_until([&] {
      if (robot_state() == "HOLD") send("active");
      std::this_thread::sleep_for(200ms);
      return robot_state() == "ACTIVE";
    }, 30s);
    if (!active) return ::testing::AssertionFailure() << "active: robot " << robot_state() << "\n" << logs();
    return ::testing::AssertionSuccess();
  }

  void release_band() { ::kill(sim_->pid(), SIGUSR1); }

  /// The bridge's "-> DAMPING (cause)" lines so far.
  std::vector<std::string> damping_causes() { return ft::damping_causes(file_text(dir_ / "robot_logs" / "robot.log")); }

  /// Stops both launchers (exit 0 expected) and the sim.
  ::testing::AssertionResult stop() {
    stopped_ = true;
    laptop_->kill_now(SIGTERM);
    robot_->kill_now(SIGTERM);
    const int l = laptop_->wait(30s), r = robot_->wait(30s);
    sim_->kill_now(SIGTERM);
    sim_->wait(10s);
    if (l != 0 || r != 0) return ::testing::AssertionFailure() << "launchers exited " << l << ", " << r << "\n" << logs();
    return ::testing::AssertionSuccess();
  }

  std::string logs() {
    std::string text;
    for (auto* p : {&sim_, &robot_, &laptop_}) {
      if (*p) (*p)->wait_for_output("\x7f\x7f", 30ms);  // read what they wrote so far
    }
    if (sim_) text += "--- sim\n" + sim_->output();
    if (robot_) text += "\n--- robot launcher\n" + robot_->output();
    if (laptop_) text += "\n--- laptop launcher\n" + laptop_->output();
    text += "\n--- robot.log\n" + file_text(dir_ / "robot_logs" / "robot.log");
    for (const char* s : {"odometry", "fusion", "reference", "policy"}) {
      text += std::string("\n--- ") + s + ".log\n" + file_text(dir_ / "laptop_logs" / (std::string(s) + ".log"));
    }
    return text;
  }

 private:
  static fs::path make_dir() {
    char tmpl[] = "/tmp/scenebot_two_hosts_XXXXXX";
    return fs::path(mkdtemp(tmpl));
  }

  fs::path source_, dir_;
  Hosts net_;
  std::map<std::string, std::string> link_env_;
  std::string scene_;
  bool stopped_ = false;
  std::optional<Process> sim_, robot_, laptop_;
  std::mutex mutex_;
  ft::LowCmdAudit audit_;
  std::optional<msg::GroundTruth> truth_sample_;
  long truths_ = 0;
  std::map<std::string, msg::Health> health_sample_;
  std::map<std::string, long> heartbeats_;
  std::vector<std::string> robot_states_;
  std::unique_ptr<st::Participant> recorder_, operator_;
  std::optional<st::Subscriber<msg::GroundTruth>> truth_;
  std::optional<st::Subscriber<unitree_hg::msg::LowCmd>> lowcmd_;
  std::optional<st::Subscriber<msg::Health>> health_;
  std::optional<st::Subscriber<msg::JointTargets>> targets_;
  long targets_n_ = 0;
  Clock::time_point last_target_{};
  Clock::duration max_target_gap_{};
  std::optional<st::Publisher<msg::EStop>> arm_;
  std::optional<st::Subscriber<msg::PointCloud>> lidar_;
  Clouds clouds_;
  std::uint64_t last_cloud_seq_ = 0;
};

std::string variant() { return test_vendor() + (test_security() ? "-sec" : ""); }

}  // namespace

namespace {

// Released from the band, the standing policy holds the robot 10 s across the link: the pelvis
// within 3 cm vertically and `max_xy_m` horizontally, the bridge ACTIVE throughout, every LowCmd
// safe, no damping.
void stand_ten_seconds(Rig& rig, const std::string& link, double max_xy_m) {
  ASSERT_TRUE(rig.start());
  ASSERT_TRUE(rig.arm_to_active());
  std::this_thread::sleep_for(1s);  // past the first policy steps
  rig.release_band();               // the policy alone holds the robot from here
  std::this_thread::sleep_for(1s);
  const auto start = rig.truth();
  ASSERT_TRUE(start);
  const long truths_before = rig.truths(), lowcmds_before = rig.audit().received();
  double worst_xy = 0, worst_z = 0;
  rig.targets_since_last();
  const auto hold_until = Clock::now() + 10s;
  while (Clock::now() < hold_until) {
    const auto now = rig.truth();
    worst_xy = std::max(worst_xy, std::hypot(now->root_pos_w[0] - start->root_pos_w[0], now->root_pos_w[1] - start->root_pos_w[1]));
    worst_z = std::max(worst_z, std::abs(now->root_pos_w[2] - start->root_pos_w[2]));
    ASSERT_EQ(rig.robot_state(), "ACTIVE") << [&] {
      const auto [n, gap_ms] = rig.targets_since_last();
      return "targets on the robot: " + std::to_string(n) + ", longest gap " + std::to_string(gap_ms) + " ms\n" + rig.logs();
    }();
    std::this_thread::sleep_for(20ms);
  }
  const auto [targets, target_gap_ms] = rig.targets_since_last();
  const long truths = rig.truths() - truths_before, lowcmds = rig.audit().received() - lowcmds_before;
  const Rig::Clouds clouds = rig.clouds_since_last();
  std::printf("%s across the veth%s: pelvis at most %.1f mm vertically, %.1f mm horizontally in 10 s; %ld ground truths, "
              "%ld LowCmds (%ld unsafe), %ld targets (longest gap %.1f ms), %ld LiDAR scans on the laptop (%ld-%ld points, %ld lost, %ld damaged); "
              "heartbeats from the laptop: odometry %ld, fusion %ld, reference %ld, policy %ld\n",
              variant().c_str(), link.c_str(), 1000 * worst_z, 1000 * worst_xy, truths, lowcmds, rig.audit().unsafe(), targets, target_gap_ms,
              clouds.received, clouds.min_points, clouds.max_points, clouds.lost, clouds.damaged, rig.heartbeats("odometry"), rig.heartbeats("fusion"), rig.heartbeats("reference"), rig.heartbeats("policy"));
  EXPECT_LT(worst_z, 0.03) << "pelvis height within 3 cm";
  EXPECT_LT(worst_xy, max_xy_m) << "pelvis horizontally";
  // 10 s at 200 Hz (ground truth) and 500 Hz (LowCmd): on the robot's own network, nearly all of them
  EXPECT_GT(truths, 1500) << "ground truth samples in 10 s";
  EXPECT_GT(lowcmds, 4000) << "LowCmd samples in 10 s";
  EXPECT_GT(targets, 450) << "policy targets at 50 Hz across the link in 10 s";
  EXPECT_EQ(rig.audit().unsafe(), 0) << rig.audit().first_unsafe();
  EXPECT_TRUE(rig.damping_causes().empty()) << "the bridge damped: " << rig.logs();
  EXPECT_TRUE(rig.stop());
}

}  // namespace

TEST(TwoHosts, LaptopAndRobotStandTenSeconds) {
  if (const auto why = Hosts::unavailable()) GTEST_SKIP() << *why;
  Rig rig("split-" + variant());
  stand_ten_seconds(rig, "", 0.06);  // e2e.DeployLoop's bound
}

// The same with every sample of rt/scenebot/* from either machine written 10 ms late (the fault
// layer on the services' publishers): a 10 ms link each way, so the policy answers states 20 ms
// old or older. The bridge keeps driving and the robot stands; the standing policy, trained
// without latency, drifts about twice as far (README "Faults"), hence 20 cm here.
TEST(TwoHosts, DelayedLinkKeepsDriving) {
  if (const auto why = Hosts::unavailable()) GTEST_SKIP() << *why;
  Rig rig("delay-" + variant(), {{"SCENEBOT_FAULTS", "topic=rt/scenebot/*,delay_ms=10"}});
  stand_ten_seconds(rig, " with 10 ms delay each way", 0.20);
}

namespace {

// Loss on the link into `host`: `numgen random mod 100 < percent drop` on its input. Only on input:
// a packet dropped on output fails the sender's sendmsg (EPERM), which the DDS stacks retry, so an
// output rule lost nothing (measured: 501-504 of 500 targets through a 5 % output rule). Loss
// both ways is an input rule on each host.
void set_loss(const Hosts& net, const std::string& host, int percent, std::string* output) {
  net.run(host, {"nft", "delete", "table", "inet", "sbloss"});  // none the first time
  if (percent == 0) return;
  const std::string rule = "numgen random mod 100 < " + std::to_string(percent) + " drop";
  const std::string script = "table inet sbloss {\n"
                             "  chain in { type filter hook input priority 0; iifname \"" + std::string(Hosts::kLink) + "\" " + rule + "; }\n"
                             "}\n";
  const fs::path file = fs::temp_directory_path() / ("sbloss-" + std::to_string(::getpid()) + ".nft");
  std::ofstream(file) << script;
  const int rc = net.run(host, {"nft", "-f", file.string()}, output);
  fs::remove(file);
  if (rc != 0) throw std::runtime_error("nft failed: " + *output);
}

bool have_nft() { return ::access("/usr/sbin/nft", X_OK) == 0 || ::access("/sbin/nft", X_OK) == 0; }

}  // namespace

TEST(TwoHosts, LinkFaultsDampOrKeepDriving) {
  if (const auto why = Hosts::unavailable()) GTEST_SKIP() << *why;
  Rig rig("faults-" + variant(), {}, scenebot::robot::g1::asset_path("g1_room.xml"));  // full 20,000-point scans
  ASSERT_TRUE(rig.start());
  ASSERT_TRUE(rig.arm_to_active());  // on the band throughout: a damped robot stays up
  std::this_thread::sleep_for(1s);
  const auto hold = [&](std::chrono::seconds how_long, bool must_stay_active) {
    const auto until = Clock::now() + how_long;
    bool left = false;
    while (Clock::now() < until) {
      left = left || rig.robot_state() != "ACTIVE";
      if (must_stay_active && left) break;
      std::this_thread::sleep_for(20ms);
    }
    return !left;
  };

  if (have_nft()) {
    std::string out;
    // 1 % and 5 % loss both ways for 10 s each: ACTIVE throughout, or damped on the watchdog only
    // (no fresh target for 60 ms), and re-armed by the operator afterwards
    for (const int percent : {1, 5}) {
      ASSERT_EQ(rig.robot_state(), "ACTIVE");
      const std::size_t causes_before = rig.damping_causes().size();
      const long before = rig.audit().received();
      rig.targets_since_last();
      rig.clouds_since_last();
      for (const char* host : {"laptop", "robot"}) set_loss(rig.net(), host, percent, &out);
      const bool stayed = hold(10s, false);
      for (const char* host : {"laptop", "robot"}) set_loss(rig.net(), host, 0, &out);
      const auto [targets, gap_ms] = rig.targets_since_last();
      const Rig::Clouds clouds = rig.clouds_since_last();
      const auto causes = rig.damping_causes();
      std::printf("%d %% loss, 10 s: %s (%zu damping), %ld targets on the robot (longest gap %.1f ms), %ld LowCmds; "
                  "%ld LiDAR scans on the laptop (%ld-%ld points), %ld lost, %ld damaged\n", percent,
                  stayed ? "stayed ACTIVE" : "damped", causes.size() - causes_before, targets, gap_ms,
                  rig.audit().received() - before, clouds.received, clouds.min_points, clouds.max_points, clouds.lost, clouds.damaged);
      // 20,000-point scans (about 290 fragments each) at 10 Hz: repaired, none lost or damaged at 1 %
      EXPECT_GT(clouds.received, 80) << percent << " % loss";
      EXPECT_GT(clouds.min_points, 19000) << "the room returns every ray";
      EXPECT_EQ(clouds.damaged, 0) << percent << " % loss";
      if (percent == 1) {
        EXPECT_EQ(clouds.lost, 0) << "1 % loss";
      }
      for (std::size_t i = causes_before; i < causes.size(); ++i) EXPECT_EQ(causes[i], "target timeout") << rig.logs();
      EXPECT_GT(targets, 50 * 10 * (100 - 3 * percent) / 100 / 2) << "targets still crossing the lossy link";
      if (!stayed) {
        ASSERT_TRUE(rig.arm_to_active()) << "after " << percent << " % loss";
        std::this_thread::sleep_for(1s);
      }
    }
  } else {
    std::printf("no nft: the loss cases are skipped (apt-get install nftables)\n");
  }

  // outages: the link down 200 ms, then 2 s. Damped on the watchdog, damped it stays, the operator re-arms.
  for (const auto outage : {200ms, 2000ms}) {
    ASSERT_EQ(rig.robot_state(), "ACTIVE");
    const std::size_t causes_before = rig.damping_causes().size();
    const std::size_t reports_before = rig.reports();
    rig.net().set_link("laptop", false);
    std::this_thread::sleep_for(outage);
    rig.net().set_link("laptop", true);
    EXPECT_TRUE(rig.reported_since("DAMPING", reports_before)) << outage.count() << " ms outage\n" << rig.logs();
    std::this_thread::sleep_for(3s);  // the targets are back; re-arming is the operator's
    EXPECT_EQ(rig.robot_state(), "DAMPING") << outage.count() << " ms outage, 3 s after";
    // the operator re-arms once the targets flow steadily again (1 s without a 45 ms gap)
    const auto back = Clock::now();
    rig.targets_since_last();
    const bool steady = st::detail::wait_until([&] {
      std::this_thread::sleep_for(1s);
      const auto [n, gap_ms] = rig.targets_since_last();
      return n >= 45 && gap_ms < 45;
    }, 20s);
    std::printf("  targets steady %.1f s after the link came back (+3 s): %s\n",
                std::chrono::duration<double>(Clock::now() - back).count(), steady ? "yes" : "no");
    const auto causes = rig.damping_causes();
    ASSERT_EQ(causes.size(), causes_before + 1) << rig.logs();
    EXPECT_EQ(causes.back(), "target timeout");
    std::printf("link down %lld ms: DAMPING (%s), still DAMPING 3 s after it came back\n",
                static_cast<long long>(outage.count()), causes.back().c_str());
    ASSERT_TRUE(rig.arm_to_active()) << "after the " << outage.count() << " ms outage";
    std::this_thread::sleep_for(1s);
  }
  EXPECT_GT(rig.audit().received(), 10000);
  EXPECT_EQ(rig.audit().unsafe(), 0) << rig.audit().first_unsafe();
  EXPECT_TRUE(rig.stop());
}

// TwoHosts.LowStateRoundTripAcrossTheLink: a LowState_ (sensor QoS, as rt/lowstate) pinged across the
// veth to an echo in the other namespace (this binary again, SCENEBOT_TEST_PONG=1), unicast peers,
// 2000 round trips back to back, then again with 1 % loss each way on the link. Prints p50/p99 (no
// timing is asserted); asserts the echoes lost: none without loss, about 2 % (two filters) with it.
namespace {

constexpr const char* kPing = "test/two_hosts/ping";
constexpr const char* kPong = "test/two_hosts/pong";

struct RoundTrips {
  std::vector<double> rtt_us;
  int lost = 0;
  double percentile(double q) const {
    std::vector<double> v = rtt_us;
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  }
};

RoundTrips ping(st::Publisher<unitree_hg::msg::LowState>& pub, std::mutex& m, std::condition_variable& cv, std::uint32_t& echoed,
                std::uint32_t& tick, int n) {
  RoundTrips r;
  unitree_hg::msg::LowState s;
  for (int i = 0; i < n; ++i) {
    std::unique_lock lock(m);
    s.tick = ++tick;
    const auto sent = Clock::now();
    lock.unlock();
    pub.publish(s);
    lock.lock();
    if (cv.wait_for(lock, 100ms, [&] { return echoed == s.tick; })) {
      r.rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - sent).count());
    } else {
      ++r.lost;
    }
  }
  return r;
}

}  // namespace

TEST(TwoHosts, LowStateRoundTripAcrossTheLink) {
  if (const char* pong = std::getenv("SCENEBOT_TEST_PONG"); pong && std::string(pong) == "1") {
    // the echo side, started by the case below inside the other namespace
    auto participant = st::Participant::create(st::TransportConfig::from_environment());
    st::Publisher<unitree_hg::msg::LowState> back(*participant, kPong, st::Qos::sensor());
    st::Subscriber<unitree_hg::msg::LowState> in(*participant, kPing, st::Qos::sensor(),
                                                 [&](const unitree_hg::msg::LowState& s) { back.publish(s); });
    std::this_thread::sleep_for(std::chrono::seconds(std::atoi(std::getenv("SCENEBOT_TEST_PONG_S"))));
    return;
  }
  if (const auto why = Hosts::unavailable()) GTEST_SKIP() << *why;
  const std::string vendor = test_vendor();
  Hosts net("rtt-" + vendor, {"a", "b"}, 26);
  Process echo(net.exec("b", {scenebot::testing::bin_dir() + "/two_hosts_test", "--gtest_filter=TwoHosts.LowStateRoundTripAcrossTheLink"},
                        {{"SCENEBOT_TEST_PONG", "1"}, {"SCENEBOT_TEST_PONG_S", "60"}, {"SCENEBOT_INTERFACE", net.address("b")},
                         {"SCENEBOT_PEERS", net.address("a")}, {"SCENEBOT_DDS", vendor},
                         {"SCENEBOT_DOMAIN", std::to_string(test_domain())}}));
  st::TransportConfig t;
  t.vendor = st::parse_vendor(vendor);
  t.domain_id = test_domain();
  t.interface_address = net.address("a");
  t.peers = {net.address("b")};
  std::mutex m;
  std::condition_variable cv;
  std::uint32_t echoed = 0, tick = 0;
  std::unique_ptr<st::Participant> participant;
  std::optional<st::Publisher<unitree_hg::msg::LowState>> pub;
  std::optional<st::Subscriber<unitree_hg::msg::LowState>> sub;
  {
    InNamespace here(net.ns("a"));
    participant = st::Participant::create(t);
    pub.emplace(*participant, kPing, st::Qos::sensor());
    sub.emplace(*participant, kPong, st::Qos::sensor(), [&](const unitree_hg::msg::LowState& s) {
      std::lock_guard lock(m);
      echoed = s.tick;
      cv.notify_all();
    });
  }
  // matched both ways, and the echo answering: the first round trips that come back
  ASSERT_TRUE(st::detail::wait_until([&] { return pub->matched() >= 1 && sub->matched() >= 1; }, 30s)) << [&] {
    echo.wait_for_output("\x7f\x7f", 50ms);
    return echo.output();
  }();
  ASSERT_TRUE(st::detail::wait_until([&] { return !ping(*pub, m, cv, echoed, tick, 1).rtt_us.empty(); }, 20s));
  ping(*pub, m, cv, echoed, tick, 200);  // warm-up
  const RoundTrips clean = ping(*pub, m, cv, echoed, tick, 2000);
  std::string out;
  for (const char* host : {"a", "b"}) set_loss(net, host, 1, &out);  // each ping and each echo pass one 1 % filter
  const RoundTrips lossy = ping(*pub, m, cv, echoed, tick, 2000);
  for (const char* host : {"a", "b"}) set_loss(net, host, 0, &out);
  std::printf("%s LowState round trip across the veth: p50 %.0f us, p99 %.0f us, %d of 2000 lost; with 1 %% loss each way: "
              "p50 %.0f us, p99 %.0f us, %d of 2000 lost\n",
              vendor.c_str(), clean.percentile(0.5), clean.percentile(0.99), clean.lost, lossy.percentile(0.5), lossy.percentile(0.99),
              lossy.lost);
  EXPECT_LE(clean.lost, 2) << "no loss on the link: an echo may be late on a loaded machine, not lost";
  // 2000 x (1 - 0.99^2) = 39.8 expected, sd 6.3: within 5 sd
  EXPECT_GE(lossy.lost, 8);
  EXPECT_LE(lossy.lost, 72);
  sub.reset();
  pub.reset();
  participant.reset();
}
