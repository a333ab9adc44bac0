// DDS-Security over loopback DDS with the files scripts/security/make_ca.sh makes (docs/SECURITY.md):
// authenticated services exchange samples; an unauthenticated participant can neither publish joint
// targets that a secured reader accepts nor read the root state; an identity cannot use a topic its
// permissions do not list; Unitree's own topics stay open; bad security settings are errors naming
// the file. Each case runs once per vendor pair (writer's vendor _to_ reader's vendor), in the
// domain SCENEBOT_TEST_DOMAIN, with a CA made for that domain in a temporary folder.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>

#include "../support/process.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace fs = std::filesystem;
namespace st = scenebot::transport;
namespace msg = scenebot::msg;
using namespace std::chrono_literals;
using scenebot::testing::Process;

namespace {

// The secured handshake (certificates, permissions, keys) takes seconds on a loaded 2-core machine.
constexpr auto kMatchTimeout = 40s;
// Samples a writer with a fixed count sends, at 50 Hz: 3 s of traffic.
constexpr int kSamples = 150;

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d != nullptr ? std::atoi(d) : 90;
}

// make_ca.sh's output for this process's domain, made once per set of options, removed at exit.
class SecurityDir {
 public:
  /// The default files (Unitree's topics open, rtps_protection NONE).
  static const fs::path& get() { return with(""); }
  /// --closed --rtps-protection ENCRYPT: no unauthenticated participant at all, whole messages encrypted.
  static const fs::path& closed() { return with("--closed --rtps-protection ENCRYPT"); }
  ~SecurityDir() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

 private:
  static const fs::path& with(const std::string& options) {
    static std::map<std::string, std::unique_ptr<SecurityDir>> made;
    auto& dir = made[options];
    if (!dir) dir.reset(new SecurityDir(options));
    return dir->ca_;
  }
  explicit SecurityDir(const std::string& options) {
    char tmpl[] = "/tmp/scenebot_security_XXXXXX";
    if (mkdtemp(tmpl) == nullptr) throw std::runtime_error("mkdtemp failed");
    root_ = tmpl;
    ca_ = root_ / "ca";
    const fs::path log = root_ / "make_ca.log";
    const std::string cmd = "bash '" + std::string(SCENEBOT_SOURCE_DIR) + "/scripts/security/make_ca.sh' '" +
                            ca_.string() + "' --domain " + std::to_string(test_domain()) + " " + options + " > '" +
                            log.string() + "' 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      std::ifstream in(log);
      throw std::runtime_error("make_ca.sh failed: " + std::string(std::istreambuf_iterator<char>(in), {}));
    }
  }
  fs::path root_, ca_;
};

st::TransportConfig open_config(st::Vendor vendor) {
  st::TransportConfig c;
  c.vendor = vendor;
  c.domain_id = test_domain();
  return c;
}

// --- the wire: every participant a scenebot-security-probe process, as the services are ---------

struct Pair {
  st::Vendor writer;
  st::Vendor reader;
};

std::string pair_name(const testing::TestParamInfo<Pair>& info) {
  return std::string(st::to_string(info.param.writer)) + "_to_" + std::string(st::to_string(info.param.reader));
}

// "received genuine G rogue R" -> {G, R}; {-1, -1} when absent.
std::pair<int, int> received(const std::string& out) {
  std::smatch m;
  if (std::regex_search(out, m, std::regex("received genuine (\\d+) rogue (\\d+)"))) {
    return {std::stoi(m[1]), std::stoi(m[2])};
  }
  return {-1, -1};
}
int published(const std::string& out) {
  std::smatch m;
  return std::regex_search(out, m, std::regex("published (\\d+)")) ? std::stoi(m[1]) : -1;
}

// Starts probes and holds the files that pace them (a temporary folder per test).
class Probes : public testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/scenebot_security_run_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    run_dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(run_dir_, ec);
  }
  // A probe: `identity` empty = unauthenticated; `role` is {"--write", kind} or {"--read", kind}.
  std::unique_ptr<Process> probe(st::Vendor vendor, const std::string& identity, std::vector<std::string> role,
                                 const fs::path& security_dir = SecurityDir::get()) {
    std::vector<std::string> argv{scenebot::testing::bin_dir() + "/scenebot-security-probe",
                                  "--dds",
                                  std::string(st::to_string(vendor)),
                                  "--domain",
                                  std::to_string(test_domain()),
                                  "--stop",
                                  stop_file()};
    if (!identity.empty()) argv.insert(argv.end(), {"--security-dir", security_dir.string(), "--identity", identity});
    argv.insert(argv.end(), role.begin(), role.end());
    return std::make_unique<Process>(argv);
  }
  std::string file(const std::string& name) const { return (run_dir_ / name).string(); }
  std::string stop_file() const { return file("stop"); }
  static void touch(const std::string& path) { std::ofstream(path).close(); }
  // Waits for "matched" from each; on failure the test ends naming the one that did not.
  static void expect_matched(const std::vector<std::pair<const char*, Process*>>& probes) {
    for (const auto& [name, p] : probes) {
      ASSERT_TRUE(p->wait_for_output("matched", kMatchTimeout)) << name << " never matched:\n" << p->output();
    }
  }
  fs::path run_dir_;
};

class Secured : public Probes, public testing::WithParamInterface<Pair> {};

std::string both(const char* a, Process& pa, const char* b, Process& pb) {
  return std::string(a) + ":\n" + pa.output() + "\n" + b + ":\n" + pb.output();
}

// (a) policy (secured) -> robot (secured): they authenticate, match on both ends and samples arrive.
TEST_P(Secured, AuthenticatedPolicyTargetsReachTheRobot) {
  auto robot = probe(GetParam().reader, "robot", {"--read", "joint_targets"});
  auto policy = probe(GetParam().writer, "policy",
                      {"--write", "joint_targets", "--count", std::to_string(kSamples), "--go", file("go")});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"robot's reader", robot.get()}, {"policy's writer", policy.get()}}));
  touch(file("go"));
  EXPECT_EQ(policy->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(robot->wait(30s), 0);
  SCOPED_TRACE(both("robot", *robot, "policy", *policy));
  const auto [genuine, rogue] = received(robot->output());
  std::printf("secured joint targets: %d of %d received\n", genuine, published(policy->output()));
  EXPECT_EQ(published(policy->output()), kSamples);
  EXPECT_GE(genuine, kSamples / 2);  // best effort on a loaded machine: most, not necessarily all
  EXPECT_LE(genuine, kSamples);
  EXPECT_EQ(rogue, 0);
}

// (b) Unauthenticated writers of both vendors publish joint targets while the secured policy does:
// the robot's secured reader takes only the policy's, while an unauthenticated reader (the control,
// showing the rogues really were on the wire) takes theirs.
TEST_P(Secured, UnauthenticatedJointTargetsAreIgnored) {
  auto robot = probe(GetParam().reader, "robot", {"--read", "joint_targets"});
  auto policy = probe(GetParam().writer, "policy", {"--write", "joint_targets", "--go", file("go")});
  auto control = probe(GetParam().reader, "", {"--read", "joint_targets"});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"robot's reader", robot.get()}, {"policy's writer", policy.get()}}));
  touch(file("go"));
  ASSERT_TRUE(robot->wait_for_output("first genuine", 20s)) << "the secured pair exchanged nothing\n"
                                                            << robot->output();
  // The rogues wait up to 5 s to match a reader (the control matches them in well under that),
  // then publish for 3 s.
  std::vector<std::string> rogue_role{
      "--write", "joint_targets", "--rogue", "--count", std::to_string(kSamples), "--match-timeout", "5"};
  auto rogue_fast = probe(st::Vendor::kFastDds, "", rogue_role);
  auto rogue_cyclone = probe(st::Vendor::kCycloneDds, "", rogue_role);
  EXPECT_EQ(rogue_fast->wait(60s), 0);
  EXPECT_EQ(rogue_cyclone->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(policy->wait(30s), 0);
  EXPECT_EQ(robot->wait(30s), 0);
  EXPECT_EQ(control->wait(30s), 0);
  SCOPED_TRACE(both("robot", *robot, "policy", *policy) + "\nrogue fast:\n" + rogue_fast->output() +
               "\nrogue cyclone:\n" + rogue_cyclone->output() + "\ncontrol reader:\n" + control->output());
  const auto [genuine, rogue] = received(robot->output());
  const auto [control_genuine, control_rogue] = received(control->output());
  std::printf(
      "robot's secured reader: %d genuine of %d, %d of %d unauthenticated; unauthenticated control reader: "
      "%d rogue, %d genuine\n",
      genuine, published(policy->output()), rogue, published(rogue_fast->output()) + published(rogue_cyclone->output()),
      control_rogue, control_genuine);
  EXPECT_GE(genuine, published(policy->output()) / 2);
  EXPECT_EQ(rogue, 0) << "the secured robot accepted joint targets from an unauthenticated participant";
  EXPECT_GE(control_rogue, kSamples / 2) << "the rogues were not on the wire: the zero above proves nothing";
  EXPECT_EQ(control_genuine, 0) << "the unauthenticated control read the policy's secured joint targets";
}

// (b) Unauthenticated readers of both vendors subscribe to the root state the secured fusion
// publishes: they get none of it, while the secured policy's reader gets the stream. An
// unauthenticated writer on the same topic (the control) shows the rogue readers were listening.
TEST_P(Secured, UnauthenticatedReaderGetsNoRootState) {
  auto policy = probe(GetParam().reader, "policy", {"--read", "root_state"});
  auto rogue_fast = probe(st::Vendor::kFastDds, "", {"--read", "root_state"});
  auto rogue_cyclone = probe(st::Vendor::kCycloneDds, "", {"--read", "root_state"});
  auto fusion = probe(GetParam().writer, "fusion", {"--write", "root_state", "--go", file("go")});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"policy's reader", policy.get()}, {"fusion's writer", fusion.get()}}));
  touch(file("go"));
  ASSERT_TRUE(policy->wait_for_output("first genuine", 20s)) << policy->output();
  auto control = probe(GetParam().writer, "",
                       {"--write", "root_state", "--rogue", "--count", std::to_string(kSamples), "--readers", "2",
                        "--match-timeout", "10"});
  EXPECT_EQ(control->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(fusion->wait(30s), 0);
  for (auto* p : {policy.get(), rogue_fast.get(), rogue_cyclone.get()}) EXPECT_EQ(p->wait(30s), 0);
  SCOPED_TRACE(both("policy", *policy, "fusion", *fusion) + "\nrogue fast:\n" + rogue_fast->output() +
               "\nrogue cyclone:\n" + rogue_cyclone->output() + "\ncontrol writer:\n" + control->output());
  const auto [secured_n, secured_rogue] = received(policy->output());
  const auto [fast_n, fast_control] = received(rogue_fast->output());
  const auto [cyclone_n, cyclone_control] = received(rogue_cyclone->output());
  std::printf(
      "root state: secured reader %d of %d; unauthenticated readers %d (fast) and %d (cyclone), while they "
      "got %d and %d from the unauthenticated control writer\n",
      secured_n, published(fusion->output()), fast_n, cyclone_n, fast_control, cyclone_control);
  EXPECT_GE(secured_n, published(fusion->output()) / 2);
  EXPECT_EQ(secured_rogue, 0) << "the secured policy accepted root state from an unauthenticated writer";
  EXPECT_EQ(fast_n, 0) << "an unauthenticated Fast DDS reader read the secured root state";
  EXPECT_EQ(cyclone_n, 0) << "an unauthenticated Cyclone DDS reader read the secured root state";
  EXPECT_GE(fast_control, kSamples / 2) << "the Fast DDS rogue was not listening: its zero proves nothing";
  EXPECT_GE(cyclone_control, kSamples / 2) << "the Cyclone DDS rogue was not listening: its zero proves nothing";
}

// (c) The reference identity may publish rt/scenebot/reference, but neither publish joint targets
// nor read the root state: the vendor refuses those endpoints. Its allowed topic still works.
TEST_P(Secured, PermissionsRefuseTopicsTheIdentityDoesNotList) {
  auto write_targets = probe(GetParam().writer, "reference", {"--write", "joint_targets", "--count", "1"});
  EXPECT_EQ(write_targets->wait(60s), 3) << write_targets->output();
  EXPECT_NE(write_targets->output().find(std::string("refused: ")), std::string::npos) << write_targets->output();
  EXPECT_NE(write_targets->output().find(scenebot::topics::kJointTargets), std::string::npos)
      << write_targets->output();
  auto read_root = probe(GetParam().writer, "reference", {"--read", "root_state"});
  EXPECT_EQ(read_root->wait(60s), 3) << read_root->output();
  EXPECT_NE(read_root->output().find(scenebot::topics::kRootState), std::string::npos) << read_root->output();

  auto policy = probe(GetParam().reader, "policy", {"--read", "reference"});
  auto reference = probe(GetParam().writer, "reference",
                         {"--write", "reference", "--count", std::to_string(kSamples / 3), "--go", file("go")});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"policy's reader", policy.get()}, {"reference's writer", reference.get()}}));
  touch(file("go"));
  EXPECT_EQ(reference->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(policy->wait(30s), 0);
  SCOPED_TRACE(both("policy", *policy, "reference", *reference));
  const auto [n, rogue] = received(policy->output());
  std::printf("reference frames (the identity's allowed topic): %d of %d\n", n, published(reference->output()));
  EXPECT_GE(n, kSamples / 6);
  EXPECT_EQ(rogue, 0);
}

// Unitree's topics stay open (governance): the robot's firmware has no DDS-Security, and the
// secured fusion still reads its rt/lowstate.
TEST_P(Secured, UnitreeLowStateFromAnUnauthenticatedRobotStillArrives) {
  auto fusion = probe(GetParam().reader, "fusion", {"--read", "lowstate"});
  auto firmware = probe(GetParam().writer, "",
                        {"--write", "lowstate", "--count", std::to_string(kSamples / 3), "--go", file("go")});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"fusion's reader", fusion.get()}, {"firmware's writer", firmware.get()}}));
  touch(file("go"));
  EXPECT_EQ(firmware->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(fusion->wait(30s), 0);
  SCOPED_TRACE(both("fusion", *fusion, "firmware", *firmware));
  const auto [n, rogue] = received(fusion->output());
  std::printf("rt/lowstate from an unauthenticated writer to the secured fusion: %d of %d\n", n,
              published(firmware->output()));
  EXPECT_GE(n, kSamples / 6);
}

// make_ca.sh --closed --rtps-protection ENCRYPT: whole RTPS messages encrypted, and no unauthenticated
// participant at all, so even Unitree's topics are closed: the secured pair still works, while an
// unauthenticated rt/lowstate writer (which the default files let through) reaches no one.
TEST_P(Secured, ClosedDomainEncryptsWholeMessagesAndAdmitsNoOne) {
  const fs::path& closed = SecurityDir::closed();
  auto robot = probe(GetParam().reader, "robot", {"--read", "joint_targets"}, closed);
  auto policy =
      probe(GetParam().writer, "policy",
            {"--write", "joint_targets", "--count", std::to_string(kSamples / 3), "--go", file("go")}, closed);
  auto fusion = probe(GetParam().reader, "fusion", {"--read", "lowstate"}, closed);
  auto firmware = probe(
      GetParam().writer, "",
      {"--write", "lowstate", "--count", std::to_string(kSamples / 3), "--match-timeout", "10", "--go", file("go")});
  ASSERT_NO_FATAL_FAILURE(expect_matched({{"robot's reader", robot.get()}, {"policy's writer", policy.get()}}));
  touch(file("go"));
  EXPECT_EQ(policy->wait(60s), 0);
  EXPECT_EQ(firmware->wait(60s), 0);
  touch(stop_file());
  EXPECT_EQ(robot->wait(30s), 0);
  EXPECT_EQ(fusion->wait(30s), 0);
  SCOPED_TRACE(both("robot", *robot, "policy", *policy) + "\n" + both("fusion", *fusion, "firmware", *firmware));
  const int targets = received(robot->output()).first;
  const int low_states = received(fusion->output()).first;
  std::printf("closed domain: joint targets %d of %d; rt/lowstate from an unauthenticated writer %d of %d\n", targets,
              published(policy->output()), low_states, published(firmware->output()));
  EXPECT_GE(targets, kSamples / 6);
  EXPECT_EQ(low_states, 0);
}

// Fast DDS 2.9 <-> Cyclone DDS 0.10 (DESIGN.md: "the mixed-vendor handshake works only in one role
// order"): the participant with the smaller GUID begins the handshake, PKI-DH derives the GUID
// prefix from the certificate's subject (make_ca.sh's guid_prefixes.txt), and Cyclone cannot answer
// a request from Fast. policy's prefix is above robot's: policy on Fast and robot on Cyclone
// authenticate (Cyclone begins); swapped, they never match and the Cyclone side logs why.
TEST_F(Probes, MixedVendorsAuthenticateOnlyWhenCycloneBeginsTheHandshake) {
  std::ifstream prefixes(SecurityDir::get() / "guid_prefixes.txt");
  std::map<std::string, std::string> prefix;
  for (std::string line; std::getline(prefixes, line);) {
    std::istringstream fields(line);
    std::string name, value;
    if (line.rfind('#', 0) != 0 && fields >> name >> value) prefix[name] = value;
  }
  ASSERT_GT(prefix["policy"], prefix["robot"]) << "the identities' GUID order changed: this test's premise";

  auto run = [&](st::Vendor policy_vendor, st::Vendor robot_vendor, bool should_match) {
    fs::remove(stop_file());
    fs::remove(file("go"));
    auto robot = probe(robot_vendor, "robot", {"--read", "joint_targets"});
    auto policy = probe(policy_vendor, "policy",
                        {"--write", "joint_targets", "--count", "50", "--go", file("go"), "--match-timeout",
                         should_match ? "40" : "10"});
    if (should_match) expect_matched({{"robot's reader", robot.get()}, {"policy's writer", policy.get()}});
    touch(file("go"));
    EXPECT_EQ(policy->wait(90s), 0);
    touch(stop_file());
    EXPECT_EQ(robot->wait(30s), 0);
    return std::make_pair(received(robot->output()).first, policy->output() + "\n" + robot->output());
  };
  const auto [cyclone_begins, log_ok] = run(st::Vendor::kFastDds, st::Vendor::kCycloneDds, true);
  const auto [fast_begins, log_bad] = run(st::Vendor::kCycloneDds, st::Vendor::kFastDds, false);
  std::printf(
      "policy on Fast, robot on Cyclone (Cyclone begins): %d of 50; policy on Cyclone, robot on Fast (Fast "
      "begins): %d of 50\n",
      cyclone_begins, fast_begins);
  EXPECT_GE(cyclone_begins, 25) << log_ok;
  EXPECT_EQ(fast_begins, 0) << log_bad;
  EXPECT_NE(log_bad.find("Begin handshake reply failed"), std::string::npos) << log_bad;
}

// The services themselves, secured: scenebot-launch runs the simulator loop (deploy/launch/sim.yaml's
// services) with transport.security.dir set; every service takes its own identity. Each heartbeat
// must reach the launcher (whose status line shows a lifecycle state only for a heartbeat it got),
// and the loop must carry data end to end: root states (sim -> odometry -> fusion), policy steps and
// joint targets at the robot. Cyclone DDS, the vendor for secured services (docs/SECURITY.md).
// Whether the robot stays ACTIVE is e2e.DeployLoop's business: its watchdog needs an unloaded machine.
TEST_F(Probes, SecuredServicesRunTheSimulatorLoop) {
  const fs::path source(SCENEBOT_SOURCE_DIR);
  const fs::path logs = run_dir_ / "logs";
  {
    std::ofstream f(run_dir_ / "loop.yaml");
    f << "name: secured\ntransport: {domain_id: " << test_domain()
      << ", vendor: cyclonedds, security: {dir: " << SecurityDir::get().string() << "}}\nservices:\n"
      << "  - {name: sim, command: [scenebot-sim, --band]}\n"
      << "  - {name: robot, command: [scenebot-robot, --arm, --auto-active]}\n"
      << "  - {name: odometry, command: [scenebot-odometry, --config, "
      << (source / "services/odometry/config/odometry_sim.yaml").string() << "]}\n"
      << "  - {name: fusion, command: [scenebot-fusion]}\n"
      << "  - {name: reference, command: [scenebot-reference, " << (source / "deploy/motions/stand.csv").string()
      << ", --fps, '30']}\n"
      << "  - {name: policy, command: [scenebot-policy, "
      << (source / "trainer/policies/stand/policy.safetensors").string() << "]}\n";
  }
  Process launch({scenebot::testing::bin_dir() + "/../scenebot-launch", (run_dir_ / "loop.yaml").string(), "--seconds",
                  "25", "--log-dir", logs.string()});
  EXPECT_EQ(launch.wait(90s), 0) << launch.output();
  auto log = [&](const std::string& name) {
    std::ifstream in(logs / (name + ".log"));
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  auto number = [](const std::string& text, const std::string& pattern) {
    std::smatch m;
    return std::regex_search(text, m, std::regex(pattern)) ? std::stol(m[1]) : -1L;
  };
  SCOPED_TRACE(launch.output() + "\nrobot:\n" + log("robot") + "\nfusion:\n" + log("fusion") + "\npolicy:\n" +
               log("policy"));
  // The last status line: "sim: active (...) | robot: ... | ...".
  const std::string out = launch.output();
  const auto stopping = out.find("scenebot-launch: stopping");
  ASSERT_NE(stopping, std::string::npos);
  const auto line_start = out.rfind("sim: ", stopping);
  ASSERT_NE(line_start, std::string::npos);
  const std::string status = out.substr(line_start, stopping - line_start);
  for (const char* service : {"sim", "robot", "odometry", "fusion", "reference", "policy"}) {
    EXPECT_TRUE(std::regex_search(
        status, std::regex(std::string("(^| )") + service + ": (configuring|waiting|active|error|finalized)")))
        << service << "'s heartbeat never reached the launcher over the secured domain: " << status;
  }
  const long root_states = number(log("fusion"), "(\\d+) root states");
  const long steps = number(log("policy"), "(\\d+) steps");
  const long targets = number(log("robot"), "targets (\\d+)");
  std::printf("secured loop: fusion published %ld root states, policy %ld steps, robot took %ld joint targets\n",
              root_states, steps, targets);
  EXPECT_GT(root_states, 1000);  // 200 Hz for most of 25 s
  EXPECT_GT(steps, 250);         // 50 Hz once the root state flows
  EXPECT_GT(targets, 250);
}

const Pair kPairs[] = {{st::Vendor::kFastDds, st::Vendor::kFastDds},
                       {st::Vendor::kCycloneDds, st::Vendor::kCycloneDds},
                       {st::Vendor::kFastDds, st::Vendor::kCycloneDds},
                       {st::Vendor::kCycloneDds, st::Vendor::kFastDds}};
INSTANTIATE_TEST_SUITE_P(Vendors, Secured, testing::ValuesIn(kPairs), pair_name);

// --- bad settings: errors naming the file, never a participant without security ----------------

// A copy of the CA folder that a test may damage.
fs::path scratch_copy() {
  char tmpl[] = "/tmp/scenebot_security_bad_XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  fs::copy(SecurityDir::get(), dir / "ca", fs::copy_options::recursive);
  return dir;
}

std::string create_error(const st::TransportConfig& c) {
  try {
    auto p = st::Participant::create(c);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

class SecuritySettings : public testing::TestWithParam<st::Vendor> {};

TEST_P(SecuritySettings, MissingOrUnreadableFilesAreErrorsNamingThem) {
  const fs::path dir = scratch_copy();
  st::TransportConfig c = open_config(GetParam());
  c.security.directory = (dir / "ca").string();
  c.security.identity = "policy";
  EXPECT_EQ(create_error(c), "") << "the undamaged copy must work";

  fs::remove(dir / "ca/policy/key.pem");
  std::string e = create_error(c);
  EXPECT_NE(e.find("security.private_key"), std::string::npos) << e;
  EXPECT_NE(e.find((dir / "ca/policy/key.pem").string()), std::string::npos) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;

  std::ofstream(dir / "ca/policy/key.pem").close();  // empty
  e = create_error(c);
  EXPECT_NE(e.find("key.pem: is empty"), std::string::npos) << e;

  c.security.identity = "nobody";
  e = create_error(c);
  EXPECT_NE(e.find((dir / "ca/nobody/cert.pem").string()), std::string::npos) << e;

  c.security.identity = "";
  e = create_error(c);
  EXPECT_NE(e.find("no identity"), std::string::npos) << e;

  if (::geteuid() != 0) {  // root reads anything
    c.security.identity = "fusion";
    ::chmod((dir / "ca/fusion/permissions.p7s").c_str(), 0);
    e = create_error(c);
    EXPECT_NE(e.find("permissions.p7s: cannot be read"), std::string::npos) << e;
  }

  // Some files given one by one, the rest missing: named.
  st::TransportConfig partial = open_config(GetParam());
  partial.security.identity_ca = (dir / "ca/identity_ca.pem").string();
  e = create_error(partial);
  EXPECT_NE(e.find("identity_certificate is not set"), std::string::npos) << e;
  fs::remove_all(dir);
}

// Files that exist but do not verify: the vendor refuses the participant, it never runs insecure.
TEST_P(SecuritySettings, FilesThatDoNotVerifyAreRefusedByTheVendor) {
  const fs::path dir = scratch_copy();
  auto with = [&](auto mutate) {
    st::TransportConfig c = open_config(GetParam());
    c.security.directory = (dir / "ca").string();
    c.security.identity = "policy";
    mutate(c.security);
    return create_error(c);
  };
  auto refused = [](const std::string& e) {
    return e.find("refused") != std::string::npos && e.find("with DDS-Security") != std::string::npos;
  };
  // The identity checked against the wrong CA.
  std::string e = with([&](st::SecurityConfig& s) { s.identity_ca = (dir / "ca/permissions_ca.pem").string(); });
  EXPECT_TRUE(refused(e)) << e;
  EXPECT_NE(e.find((dir / "ca/policy/cert.pem").string()), std::string::npos) << e;
  // Another identity's key with this certificate: Fast DDS refuses it here; Cyclone DDS 0.10 creates
  // the participant and fails every handshake instead (docs/SECURITY.md), so it reaches no one.
  e = with([&](st::SecurityConfig& s) { s.private_key = (dir / "ca/robot/key.pem").string(); });
  if (GetParam() == st::Vendor::kFastDds) {
    EXPECT_TRUE(refused(e)) << e;
  }
  // A permissions document whose subject is another identity.
  e = with([&](st::SecurityConfig& s) { s.permissions = (dir / "ca/robot/permissions.p7s").string(); });
  EXPECT_TRUE(refused(e)) << e;
  // A governance document altered after signing.
  {
    std::ifstream in(dir / "ca/governance.p7s");
    std::string text(std::istreambuf_iterator<char>(in), {});
    const std::string from = "<rtps_protection_kind>NONE";
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, from.size(), "<rtps_protection_kind>SIGN");
    std::ofstream(dir / "ca/tampered.p7s") << text;
  }
  e = with([&](st::SecurityConfig& s) { s.governance = (dir / "ca/tampered.p7s").string(); });
  EXPECT_TRUE(refused(e)) << e;
  fs::remove_all(dir);
}

TEST(SecurityConfig, EnvironmentAndYamlSelectTheFiles) {
  const fs::path ca = SecurityDir::get();
  setenv("SCENEBOT_SECURITY_DIR", ca.c_str(), 1);
  unsetenv("SCENEBOT_SECURITY_IDENTITY");
  // The service's own identity fills in when none is named.
  st::TransportConfig t = scenebot::config::service_transport("", "", -1, "policy");
  EXPECT_EQ(t.security.resolved().identity_certificate, (ca / "policy/cert.pem").string());
  setenv("SCENEBOT_SECURITY_IDENTITY", "robot", 1);
  t = scenebot::config::service_transport("", "", -1, "policy");
  EXPECT_EQ(t.security.resolved().permissions, (ca / "robot/permissions.p7s").string());
  // A directory without an identity is an error, not "security off".
  unsetenv("SCENEBOT_SECURITY_IDENTITY");
  EXPECT_THROW(scenebot::config::service_transport("", "", -1, ""), std::invalid_argument);
  unsetenv("SCENEBOT_SECURITY_DIR");
  EXPECT_FALSE(scenebot::config::service_transport("", "", -1, "policy").security.enabled());

  // YAML: relative paths from the file's folder; an unknown key or a missing file names the line.
  const fs::path yaml = ca.parent_path() / "transport.yaml";
  std::ofstream(yaml) << "transport:\n  security:\n    dir: ca\n    identity: fusion\n";
  t = scenebot::config::service_transport(yaml.string(), "", -1, "policy");
  EXPECT_EQ(t.security.resolved().private_key, (ca / "fusion/key.pem").string());
  std::ofstream(yaml) << "transport:\n  security:\n    dir: ca\n    permisions: x.p7s\n";
  try {
    scenebot::config::service_transport(yaml.string(), "", -1, "policy");
    ADD_FAILURE() << "no error";
  } catch (const scenebot::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(":4: unknown field 'transport.security.permisions'"), std::string::npos)
        << e.what();
  }
  std::ofstream(yaml) << "transport:\n  security:\n    dir: ca\n    governance: gone.p7s\n";
  try {
    scenebot::config::service_transport(yaml.string(), "", -1, "policy");
    ADD_FAILURE() << "no error";
  } catch (const scenebot::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(":4: field 'transport.security.governance'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("gone.p7s: no such file"), std::string::npos) << e.what();
  }
  fs::remove(yaml);
}

// A service given a security directory with a missing file exits non-zero and names the file.
TEST(SecurityConfig, AServiceWithAMissingFileExitsNamingIt) {
  const fs::path dir = scratch_copy();
  fs::remove(dir / "ca/fusion/cert.pem");
  setenv("SCENEBOT_SECURITY_DIR", (dir / "ca").c_str(), 1);
  unsetenv("SCENEBOT_SECURITY_IDENTITY");
  scenebot::testing::Process fusion(
      {scenebot::testing::bin_dir() + "/../scenebot-fusion", "--domain", std::to_string(test_domain())});
  const int rc = fusion.wait(30s);
  unsetenv("SCENEBOT_SECURITY_DIR");
  EXPECT_EQ(rc, 2) << fusion.output();
  EXPECT_NE(fusion.output().find((dir / "ca/fusion/cert.pem").string() + ": no such file"), std::string::npos)
      << fusion.output();
  fs::remove_all(dir);
}

const st::Vendor kVendors[] = {st::Vendor::kFastDds, st::Vendor::kCycloneDds};
std::string vendor_name(const testing::TestParamInfo<st::Vendor>& param) {
  return std::string(st::to_string(param.param));
}
INSTANTIATE_TEST_SUITE_P(Vendors, SecuritySettings, testing::ValuesIn(kVendors), vendor_name);

}  // namespace
