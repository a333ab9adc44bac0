// Every binary follows the one transport rule (issue #23) and says at start which vendor and domain
// it is on: the config or launch file's `transport:` (domain A, Fast DDS), then SCENEBOT_DOMAIN /
// SCENEBOT_DDS over it (domain B, Cyclone DDS), then --domain / --dds over both (domain C, Fast DDS).
// Each binary is started as a process with each of the three and its first lines are read; the
// launcher's service (scenebot-fusion) must be on the launcher's choice. Three domains of its own.
#include <gtest/gtest.h>

#include <signal.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using scenebot::testing::Process;

namespace {

int base_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 150;
}

std::string bin(const std::string& name) { return scenebot::testing::bin_dir() + "/../" + name; }

struct Binary {
  const char* name;
  // the command line with the config file; the flags go at its end
  std::vector<std::string> (*command)(const std::string& config);
  const char* line;  ///< the start line's regex: groups vendor and domain
};

const fs::path kSource(SCENEBOT_SOURCE_DIR);
const char* kSummary = R"(transport dds (\w+) \([^)]*\), domain (\d+) \()";

const Binary kBinaries[] = {
    {"robot", [](const std::string& c) { return std::vector<std::string>{bin("scenebot-robot"), "--config", c, "--seconds", "0.3"}; },
     kSummary},
    {"odometry", [](const std::string& c) { return std::vector<std::string>{bin("scenebot-odometry"), "--config", c, "--seconds", "0.3"}; },
     kSummary},
    {"fusion", [](const std::string& c) { return std::vector<std::string>{bin("scenebot-fusion"), "--config", c}; }, kSummary},
    {"reference",
     [](const std::string& c) {
       return std::vector<std::string>{bin("scenebot-reference"), (kSource / "deploy/motions/stand.csv").string(), "--fps", "30",
                                       "--config", c};
     },
     kSummary},
    {"policy",
     [](const std::string& c) {
       return std::vector<std::string>{bin("scenebot-policy"), (kSource / "trainer/policies/stand/policy.safetensors").string(),
                                       "--config", c};
     },
     kSummary},
    {"sim",
     [](const std::string& c) {
       return std::vector<std::string>{bin("scenebot-sim"), "--config", c, "--no-lidar", "--seconds", "0.3"};
     },
     R"(scenebot-sim: dds (\w+), domain (\d+))"},
    {"teleop", [](const std::string& c) { return std::vector<std::string>{bin("scenebot"), "teleop", "--config", c}; }, kSummary},
    {"launch", [](const std::string& c) { return std::vector<std::string>{bin("scenebot-launch"), c, "--seconds", "1.5"}; },
     kSummary},
};

class TransportCli : public testing::TestWithParam<Binary> {};

}  // namespace

TEST_P(TransportCli, FlagThenEnvironmentThenFileThenDefault) {
  const Binary& b = GetParam();
  const int a = base_domain(), env_domain = a + 1, flag_domain = a + 2;
  char tmpl[] = "/tmp/scenebot_transport_cli_XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  const std::string config = (dir / "config.yaml").string();
  if (std::string(b.name) == "launch") {
    std::ofstream(config) << "name: cli\nlog_dir: " << (dir / "logs").string() << "\ntransport: {vendor: fastdds, domain_id: " << a
                          << "}\nservices:\n  - {name: fusion, command: [scenebot-fusion]}\n";
  } else {
    std::ofstream(config) << "transport: {vendor: fastdds, domain_id: " << a << "}\n";
  }
  struct Case {
    const char* what;
    bool env;
    bool flags;
    const char* vendor;
    int domain;
  };
  const Case cases[] = {{"the file", false, false, "fastdds", a},
                        {"the environment over the file", true, false, "cyclonedds", env_domain},
                        {"the flags over both", true, true, "fastdds", flag_domain}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(b.name) + ": " + c.what);
    if (c.env) {
      setenv("SCENEBOT_DOMAIN", std::to_string(env_domain).c_str(), 1);
      setenv("SCENEBOT_DDS", "cyclonedds", 1);
    } else {
      unsetenv("SCENEBOT_DOMAIN");
      unsetenv("SCENEBOT_DDS");
    }
    std::vector<std::string> argv = b.command(config);
    if (c.flags) {
      argv.insert(argv.end(), {"--domain", std::to_string(flag_domain), "--dds", "fastdds"});
    }
    fs::remove_all(dir / "logs");
    Process p(argv, /*stdin_pipe=*/true);  // the teleop reads its keys there
    const std::regex line(b.line);
    std::smatch m;
    bool seen = false;
    std::string out;
    for (auto until = std::chrono::steady_clock::now() + 30s; !seen && std::chrono::steady_clock::now() < until;) {
      p.wait_for_output("\n__never__", 50ms);  // reads what came meanwhile
      out = p.output();
      seen = std::regex_search(out, m, line);
    }
    ASSERT_TRUE(seen) << p.output();
    EXPECT_EQ(m[1].str(), c.vendor) << p.output();
    EXPECT_EQ(std::stoi(m[2].str()), c.domain) << p.output();
    p.write_stdin("q");
    p.close_stdin();
    if (std::string(b.name) == "fusion" || std::string(b.name) == "reference" || std::string(b.name) == "policy") p.kill_now(SIGTERM);
    const int rc = p.wait(30s);
    // stopped by itself or by SIGTERM (what it does after its start line is other tests' business)
    EXPECT_NE(rc, -9) << "it did not stop in 30 s\n" << p.output();
    if (std::string(b.name) == "launch") {
      // the launcher's choice reaches its service, whatever the file says
      std::ifstream in(dir / "logs/fusion.log");
      const std::string log((std::istreambuf_iterator<char>(in)), {});
      ASSERT_TRUE(std::regex_search(log, m, std::regex(kSummary))) << log;
      EXPECT_EQ(m[1].str(), c.vendor) << log;
      EXPECT_EQ(std::stoi(m[2].str()), c.domain) << log;
    }
  }
  unsetenv("SCENEBOT_DOMAIN");
  unsetenv("SCENEBOT_DDS");
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Binaries, TransportCli, testing::ValuesIn(kBinaries),
                         [](const testing::TestParamInfo<Binary>& i) { return std::string(i.param.name); });
