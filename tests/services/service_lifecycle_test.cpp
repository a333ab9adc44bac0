// Every service binary runs in the one skeleton (transport/service.hpp): its heartbeat on
// rt/scenebot/health goes configuring -> waiting or active -> waiting "stopping" -> finalized, with
// its own pid and rising sequence numbers, and SIGTERM ends it with exit code 0; a config file it
// cannot use ends it with exit code 2 and "scenebot-NAME: error: " naming the file. Each service in
// turn on the test's own domain, over Cyclone DDS (whose writers linger to deliver the last beats).
#include <gtest/gtest.h>

#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "scenebot/transport/heartbeat.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace st = scenebot::transport;
using scenebot::testing::Process;

namespace {

int test_domain() { return scenebot::testing::test_domain(171); }
std::string bin(const std::string& name) { return scenebot::testing::service_bin(name); }
const fs::path kSource(SCENEBOT_SOURCE_DIR);

struct Service {
  const char* name;
  std::vector<std::string> argv;  ///< without the transport flags
  bool config_flag;               ///< takes --config (the worker's config is its positional argument)
};

std::vector<Service> services() {
  return {
      {"fusion", {bin("scenebot-fusion")}, true},
      {"odometry", {bin("scenebot-odometry")}, true},
      {"reference", {bin("scenebot-reference"), (kSource / "deploy/motions/stand.csv").string(), "--fps", "30"}, true},
      {"policy", {bin("scenebot-policy"), (kSource / "trainer/policies/stand/policy.safetensors").string()}, true},
      {"robot", {bin("scenebot-robot")}, true},
      {"sim", {bin("scenebot-sim"), "--no-lidar"}, true},
      {"worker", {bin("scenebot-worker"), (kSource / "trainer/configs/stand.yaml").string(), "--envs", "2"}, false},
  };
}

struct Beat {
  std::uint8_t state;
  std::uint64_t seq;
  std::string detail;
};

}  // namespace

TEST(ServiceLifecycle, EveryServiceBeatsItsLifecycleAndStopsCleanly) {
  st::TransportConfig transport;
  transport.vendor = st::Vendor::kCycloneDds;
  transport.domain_id = test_domain();
  auto participant = st::Participant::create(transport);
  std::mutex mutex;
  std::map<std::uint32_t, std::vector<Beat>> beats;  // by pid
  st::Subscriber<scenebot::msg::Health> health(*participant, scenebot::topics::kHealth, st::Qos::latched(1),
                                               [&](const scenebot::msg::Health& h) {
                                                 std::lock_guard lock(mutex);
                                                 beats[h.pid].push_back({h.state, h.seq, h.detail});
                                               });
  const auto seen = [&](int pid) {
    std::lock_guard lock(mutex);
    return beats[static_cast<std::uint32_t>(pid)];
  };
  for (const Service& s : services()) {
    SCOPED_TRACE(s.name);
    std::vector<std::string> argv = s.argv;
    argv.insert(argv.end(), {"--dds", "cyclonedds", "--domain", std::to_string(test_domain())});
    Process p(argv);
    // up: a beat that says waiting or active
    bool up = false;
    for (auto until = std::chrono::steady_clock::now() + 60s; !up && std::chrono::steady_clock::now() < until;) {
      for (const Beat& b : seen(p.pid())) {
        up |= b.state == static_cast<std::uint8_t>(st::Lifecycle::kInactive) ||
              b.state == static_cast<std::uint8_t>(st::Lifecycle::kActive);
      }
      if (!up) std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(up) << p.output();
    EXPECT_TRUE(p.wait_for_output(std::string("scenebot-") + s.name + ": transport dds cyclonedds (--dds)", 5s))
        << p.output();
    p.kill_now(SIGTERM);
    EXPECT_EQ(p.wait(30s), 0) << p.output();
    std::this_thread::sleep_for(200ms);  // the last beats' delivery
    const std::vector<Beat> b = seen(p.pid());
    ASSERT_GE(b.size(), 3u);
    for (std::size_t i = 1; i < b.size(); ++i) EXPECT_GT(b[i].seq, b[i - 1].seq) << "beat " << i;
    // configuring may come before the match; it never comes after the service was up
    EXPECT_LE(b.front().state, static_cast<std::uint8_t>(st::Lifecycle::kActive));
    const Beat& stopping = b[b.size() - 2];
    EXPECT_EQ(stopping.state, static_cast<std::uint8_t>(st::Lifecycle::kInactive));
    EXPECT_EQ(stopping.detail, "stopping");
    EXPECT_EQ(b.back().state, static_cast<std::uint8_t>(st::Lifecycle::kFinalized));
  }
}

TEST(ServiceLifecycle, AConfigItCannotUseIsAnErrorWithExitCodeTwo) {
  const fs::path bad = fs::temp_directory_path() / ("scenebot_lifecycle_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(bad) << "transport:\n  vendor: carrier-pigeon\n";
  for (const Service& s : services()) {
    SCOPED_TRACE(s.name);
    std::vector<std::string> argv = s.argv;
    if (s.config_flag) {
      argv.insert(argv.end(), {"--config", bad.string()});
    } else {
      argv[1] = bad.string();
    }
    Process p(argv);
    EXPECT_EQ(p.wait(60s), 2) << p.output();
    EXPECT_NE(p.output().find(std::string("scenebot-") + s.name + ": error: " + bad.string() + ":2"), std::string::npos)
        << p.output();
  }
  fs::remove(bad);
}
