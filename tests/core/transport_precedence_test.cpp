// The one precedence rule for transport settings (config::choose_transport, issue #23): a
// command-line flag, then the environment (SCENEBOT_DDS, SCENEBOT_DOMAIN, SCENEBOT_SECURITY_DIR),
// then the config or launch file, then the default; each setting's origin named. In process, no DDS.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "scenebot/core/config.hpp"
#include "scenebot/deploy/launch_file.hpp"
#include "scenebot/transport/transport.hpp"

namespace fs = std::filesystem;
namespace sc = scenebot::config;
namespace st = scenebot::transport;

namespace {

class TransportPrecedence : public testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"SCENEBOT_DDS", "SCENEBOT_DOMAIN", "SCENEBOT_SECURITY_DIR", "SCENEBOT_SECURITY_IDENTITY",
                          "SCENEBOT_INTERFACE", "SCENEBOT_PEERS", "SCENEBOT_MULTICAST"})
      unsetenv(v);
    char tmpl[] = "/tmp/scenebot_precedence_XXXXXX";
    dir_ = mkdtemp(tmpl);
    file_ = (dir_ / "service.yaml").string();
    std::ofstream(file_) << "transport: {vendor: fastdds, domain_id: 7}\n";
  }
  void TearDown() override {
    for (const char* v : {"SCENEBOT_DDS", "SCENEBOT_DOMAIN", "SCENEBOT_SECURITY_DIR", "SCENEBOT_SECURITY_IDENTITY",
                          "SCENEBOT_INTERFACE", "SCENEBOT_PEERS", "SCENEBOT_MULTICAST"})
      unsetenv(v);
    fs::remove_all(dir_);
  }
  fs::path dir_;
  std::string file_;
};

}  // namespace

TEST_F(TransportPrecedence, DefaultThenFileThenEnvironmentThenFlag) {
  sc::TransportChoice c = sc::service_transport_choice("", "", -1);
  EXPECT_EQ(c.config.vendor, st::Vendor::kCycloneDds);
  EXPECT_EQ(c.config.domain_id, 0);
  EXPECT_EQ(c.summary(), "dds cyclonedds (default), domain 0 (default), security off");

  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.vendor, st::Vendor::kFastDds);
  EXPECT_EQ(c.config.domain_id, 7);
  EXPECT_EQ(c.domain_from, file_);

  setenv("SCENEBOT_DOMAIN", "41", 1);  // the environment wins over the file...
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.domain_id, 41);
  EXPECT_EQ(c.domain_from, "SCENEBOT_DOMAIN");
  EXPECT_EQ(c.config.vendor, st::Vendor::kFastDds) << "a variable that is not set leaves the file's setting";
  EXPECT_EQ(c.vendor_from, file_);
  setenv("SCENEBOT_DDS", "cyclonedds", 1);
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.vendor, st::Vendor::kCycloneDds);
  EXPECT_EQ(c.vendor_from, "SCENEBOT_DDS");

  c = sc::service_transport_choice(file_, "fastdds", 12);  // ...and a flag over both
  EXPECT_EQ(c.config.vendor, st::Vendor::kFastDds);
  EXPECT_EQ(c.config.domain_id, 12);
  EXPECT_EQ(c.summary(), "dds fastdds (--dds), domain 12 (--domain), security off");

  setenv("SCENEBOT_DOMAIN", "", 1);  // empty is unset
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.domain_id, 7);
}

TEST_F(TransportPrecedence, EnvironmentSecurityDirectoryWinsOverTheFilesAndKeepsItsIdentity) {
  const fs::path a = dir_ / "a", b = dir_ / "b";
  fs::create_directories(a);
  fs::create_directories(b);
  std::ofstream(file_) << "transport: {security: {dir: " << a.string() << ", identity: fusion}}\n";
  sc::TransportChoice c =
      sc::choose_transport(sc::yaml_section(sc::load_yaml_file(file_), "transport", file_), file_, "", -1);
  EXPECT_EQ(c.config.security.directory, a.string());
  EXPECT_EQ(c.security_from, file_);
  setenv("SCENEBOT_SECURITY_DIR", b.c_str(), 1);
  c = sc::choose_transport(sc::yaml_section(sc::load_yaml_file(file_), "transport", file_), file_, "", -1);
  EXPECT_EQ(c.config.security.directory, b.string());
  EXPECT_EQ(c.config.security.identity, "fusion");
  EXPECT_EQ(c.security_from, "SCENEBOT_SECURITY_DIR");
  EXPECT_NE(c.summary().find("security on (identity fusion, SCENEBOT_SECURITY_DIR)"), std::string::npos) << c.summary();
}

TEST_F(TransportPrecedence, BadFlagsAndVariablesAreErrorsNamingThem) {
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { sc::service_transport_choice("", "zenoh", -1); }).find("--dds: unknown DDS vendor 'zenoh'"),
            std::string::npos);
  EXPECT_NE(
      message([] { sc::service_transport_choice("", "", 233); }).find("--domain 233 is not a domain id in 0..232"),
      std::string::npos);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", -2); }).find("--domain -2"), std::string::npos);
  setenv("SCENEBOT_DOMAIN", "forty", 1);
  EXPECT_NE(
      message([] { sc::service_transport_choice("", "", -1); }).find("SCENEBOT_DOMAIN: 'forty' is not a domain id"),
      std::string::npos);
  // a flag does not hide a bad variable: the environment is read first and refused
  EXPECT_THROW(sc::service_transport_choice("", "", 3), std::invalid_argument);
  unsetenv("SCENEBOT_DOMAIN");
  setenv("SCENEBOT_DDS", "zenoh", 1);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", -1); }).find("SCENEBOT_DDS: unknown DDS vendor 'zenoh'"),
            std::string::npos);
}

TEST_F(TransportPrecedence, LaunchFileTheSameRuleWithTheLaunchersFlags) {
  const std::string launch = (dir_ / "sim.yaml").string();
  std::ofstream(launch) << "name: sim\ntransport: {domain_id: 0}\nservices:\n  - {name: a, command: [true]}\n";
  scenebot::deploy::LaunchFile f = scenebot::deploy::load_launch_file(launch);
  EXPECT_EQ(f.transport.domain_id, 0);
  EXPECT_EQ(f.transport_summary, "dds cyclonedds (default), domain 0 (" + launch + "), security off");
  // issue #23: `SCENEBOT_DOMAIN=41 scenebot-launch deploy/launch/sim.yaml` put every service on domain 0
  setenv("SCENEBOT_DOMAIN", "41", 1);
  f = scenebot::deploy::load_launch_file(launch);
  EXPECT_EQ(f.transport.domain_id, 41);
  f = scenebot::deploy::load_launch_file(launch, "fastdds", 43);
  EXPECT_EQ(f.transport.domain_id, 43);
  EXPECT_EQ(f.transport.vendor, st::Vendor::kFastDds);
  EXPECT_EQ(f.transport_summary, "dds fastdds (--dds), domain 43 (--domain), security off");
}

// A launch file's fields by config::Fields: each error names the line and the field.
TEST_F(TransportPrecedence, LaunchFileErrorsNameTheLineAndField) {
  const std::string launch = (dir_ / "bad.yaml").string();
  const auto error = [&](const std::string& text) {
    std::ofstream(launch) << text;
    try {
      scenebot::deploy::load_launch_file(launch);
    } catch (const sc::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = "name: sim\nservices:\n";
  EXPECT_EQ(error(head + "  - {name: a, command: [true], max_restarts: -1}\n"),
            launch + ":3: field 'services[0].max_restarts': must be >= 0");
  EXPECT_EQ(error(head + "  - {name: a, command: [true], restart: maybe}\n"),
            launch + ":3: field 'services[0].restart': expected true or false");
  EXPECT_EQ(error(head + "  - {name: a, command: true}\n"),
            launch + ":3: field 'services[0].command': expected a list of words");
  EXPECT_EQ(error(head + "  - {name: a, command: [true], env: [X]}\n"),
            launch + ":3: field 'services[0].env': expected a mapping");
  EXPECT_EQ(error("name: [sim]\nservices:\n  - {name: a, command: [true]}\n"),
            launch + ":1: field 'name': expected a scalar");
  EXPECT_EQ(error("nmae: sim\nservices:\n  - {name: a, command: [true]}\n"), launch + ":1: unknown field 'nmae'");
  // and a good one: the defaults where a field is left out
  std::ofstream(launch) << head << "  - {name: a, command: [true], env: {X: \"1\"}}\n";
  const auto f = scenebot::deploy::load_launch_file(launch);
  ASSERT_EQ(f.services.size(), 1u);
  EXPECT_EQ(f.services[0].max_restarts, 5);
  EXPECT_EQ(f.services[0].env.at("X"), "1");
}

// The network (issue #24): SCENEBOT_INTERFACE, SCENEBOT_PEERS, SCENEBOT_MULTICAST over the file's
// transport.interface, peers, multicast; multicast alone drops the default loopback peer.
TEST_F(TransportPrecedence, NetworkFromTheFileThenTheEnvironment) {
  std::ofstream(file_) << "transport: {interface: 10.0.0.1, peers: [10.0.0.2, 10.0.0.3]}\n";
  sc::TransportChoice c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.interface_address, "10.0.0.1");
  EXPECT_EQ(c.config.peers, (std::vector<std::string>{"10.0.0.2", "10.0.0.3"}));
  EXPECT_FALSE(c.config.multicast);
  setenv("SCENEBOT_INTERFACE", "169.254.24.2", 1);
  setenv("SCENEBOT_PEERS", "169.254.24.1,169.254.24.3", 1);
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.interface_address, "169.254.24.2");
  EXPECT_EQ(c.config.peers, (std::vector<std::string>{"169.254.24.1", "169.254.24.3"}));
  unsetenv("SCENEBOT_PEERS");
  unsetenv("SCENEBOT_INTERFACE");

  // the launch files' way: multicast in the file, the address from the environment
  std::ofstream(file_) << "transport: {domain_id: 0, multicast: true}\n";
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_TRUE(c.config.multicast);
  EXPECT_TRUE(c.config.peers.empty()) << "multicast without peers: no loopback peer";
  setenv("SCENEBOT_INTERFACE", "192.168.123.222", 1);
  c = sc::service_transport_choice(file_, "", -1);
  EXPECT_EQ(c.config.interface_address, "192.168.123.222");
  EXPECT_NE(st::cyclone_config_xml(c.config).find("<AllowMulticast>default</AllowMulticast>"), std::string::npos);
  EXPECT_EQ(st::cyclone_config_xml(c.config).find("<Peers>"), std::string::npos);
  EXPECT_NE(st::cyclone_config_xml(st::TransportConfig{}).find("<AllowMulticast>false</AllowMulticast>"),
            std::string::npos);

  std::ofstream(file_) << "transport: {peers: [], multicast: true}\n";  // peers first: still fine
  EXPECT_TRUE(sc::service_transport_choice(file_, "", -1).config.peers.empty());
  unsetenv("SCENEBOT_INTERFACE");
  setenv("SCENEBOT_MULTICAST", "1", 1);  // the variable alone: the same
  c = sc::service_transport_choice("", "", -1);
  EXPECT_TRUE(c.config.multicast);
  EXPECT_TRUE(c.config.peers.empty());
}

TEST_F(TransportPrecedence, BadNetworkSettingsAreErrorsNamingThem) {
  setenv("SCENEBOT_MULTICAST", "yes", 1);
  EXPECT_THROW(
      {
        try {
          sc::service_transport_choice("", "", -1);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "SCENEBOT_MULTICAST: 'yes' is not 0 or 1");
          throw;
        }
      },
      std::invalid_argument);
  unsetenv("SCENEBOT_MULTICAST");
  setenv("SCENEBOT_PEERS", "10.0.0.1,,10.0.0.2", 1);
  EXPECT_THROW(sc::service_transport_choice("", "", -1), std::invalid_argument);
  unsetenv("SCENEBOT_PEERS");
  std::ofstream(file_) << "transport:\n  peers: []\n";  // no peers and no multicast: nothing to discover
  try {
    sc::service_transport_choice(file_, "", -1);
    ADD_FAILURE() << "no error";
  } catch (const sc::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "service.yaml:2: field 'transport.peers': transport config: peers is empty and multicast is off"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(file_) << "transport: {multicast: maybe}\n";
  EXPECT_THROW(sc::service_transport_choice(file_, "", -1), sc::ConfigError);
  // multicast on loopback: refused when the participant is made, naming the variable to set
  st::TransportConfig t;
  t.multicast = true;
  t.peers.clear();
  try {
    st::Participant::create(t);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "multicast on 127.0.0.1 (lo has no multicast): set transport.interface or SCENEBOT_INTERFACE"),
              std::string::npos)
        << e.what();
  }
}

// ${VAR:-DEFAULT} in a launch file's words (laptop.yaml's odometry config, issue #24).
TEST_F(TransportPrecedence, LaunchFileWordsTakeADefaultWhereTheVariableIsUnset) {
  const std::string launch = (dir_ / "l.yaml").string();
  std::ofstream(launch) << "name: l\nservices:\n  - {name: a, command: [x, \"${SB_TEST_CFG:-${LAUNCH_DIR}/d.yaml}\", "
                           "\"${SB_TEST_CFG:-}z\"]}\n";
  unsetenv("SB_TEST_CFG");
  auto f = scenebot::deploy::load_launch_file(launch, "", -1);
  EXPECT_EQ(f.services.at(0).command.at(1), (dir_ / "d.yaml").string());
  EXPECT_EQ(f.services.at(0).command.at(2), "z");
  setenv("SB_TEST_CFG", "/etc/c.yaml", 1);
  f = scenebot::deploy::load_launch_file(launch, "", -1);
  EXPECT_EQ(f.services.at(0).command.at(1), "/etc/c.yaml");
  unsetenv("SB_TEST_CFG");
  std::ofstream(launch) << "name: l\nservices:\n  - {name: a, command: [x, \"${SB_TEST_CFG:-${LAUNCH_DIR}\"]}\n";
  EXPECT_THROW(scenebot::deploy::load_launch_file(launch, "", -1), sc::ConfigError);
}
