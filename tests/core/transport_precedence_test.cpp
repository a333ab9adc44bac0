// The one precedence rule for transport settings (config::choose_transport, issue #23): a
// command-line flag, then the environment (SCENEBOT_DDS, SCENEBOT_DOMAIN, SCENEBOT_SECURITY_DIR),
// then the config or launch file, then the default; each setting's origin named. In process, no DDS.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "scenebot/core/config.hpp"
#include "scenebot/deploy/launch_file.hpp"

namespace fs = std::filesystem;
namespace sc = scenebot::config;
namespace st = scenebot::transport;

namespace {

class TransportPrecedence : public testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"SCENEBOT_DDS", "SCENEBOT_DOMAIN", "SCENEBOT_SECURITY_DIR", "SCENEBOT_SECURITY_IDENTITY"}) unsetenv(v);
    char tmpl[] = "/tmp/scenebot_precedence_XXXXXX";
    dir_ = mkdtemp(tmpl);
    file_ = (dir_ / "service.yaml").string();
    std::ofstream(file_) << "transport: {vendor: fastdds, domain_id: 7}\n";
  }
  void TearDown() override {
    for (const char* v : {"SCENEBOT_DDS", "SCENEBOT_DOMAIN", "SCENEBOT_SECURITY_DIR", "SCENEBOT_SECURITY_IDENTITY"}) unsetenv(v);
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
  sc::TransportChoice c = sc::choose_transport(sc::yaml_section(sc::load_yaml_file(file_), "transport", file_), file_, "", -1);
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
  EXPECT_NE(message([] { sc::service_transport_choice("", "zenoh", -1); }).find("--dds: unknown DDS vendor 'zenoh'"), std::string::npos);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", 233); }).find("--domain 233 is not a domain id in 0..232"), std::string::npos);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", -2); }).find("--domain -2"), std::string::npos);
  setenv("SCENEBOT_DOMAIN", "forty", 1);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", -1); }).find("SCENEBOT_DOMAIN: 'forty' is not a domain id"), std::string::npos);
  // a flag does not hide a bad variable: the environment is read first and refused
  EXPECT_THROW(sc::service_transport_choice("", "", 3), std::invalid_argument);
  unsetenv("SCENEBOT_DOMAIN");
  setenv("SCENEBOT_DDS", "zenoh", 1);
  EXPECT_NE(message([] { sc::service_transport_choice("", "", -1); }).find("SCENEBOT_DDS: unknown DDS vendor 'zenoh'"), std::string::npos);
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
