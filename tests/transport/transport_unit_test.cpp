// In-process transport tests: configuration validation, bad input, and same-process delivery.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "scenebot/core/config.hpp"
#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace st = scenebot::transport;
using namespace std::chrono_literals;

TEST(Vendor, ParsesKnownNamesAndRejectsOthersByName) {
  EXPECT_EQ(st::parse_vendor("fastdds"), st::Vendor::kFastDds);
  EXPECT_EQ(st::parse_vendor("cyclonedds"), st::Vendor::kCycloneDds);
  try {
    st::parse_vendor("opendds");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'opendds'"), std::string::npos);
  }
}

TEST(TransportConfig, EnvironmentOverridesAndBadValuesNameTheVariable) {
  setenv("SCENEBOT_DDS", "fastdds", 1);
  setenv("SCENEBOT_DOMAIN", "42", 1);
  auto c = st::TransportConfig::from_environment();
  EXPECT_EQ(c.vendor, st::Vendor::kFastDds);
  EXPECT_EQ(c.domain_id, 42);
  setenv("SCENEBOT_DOMAIN", "300", 1);
  EXPECT_THROW(st::TransportConfig::from_environment(), std::invalid_argument);
  setenv("SCENEBOT_DOMAIN", "1", 1);
  setenv("SCENEBOT_DDS", "zenoh", 1);
  try {
    st::TransportConfig::from_environment();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SCENEBOT_DDS"), std::string::npos);
  }
  unsetenv("SCENEBOT_DDS");
  unsetenv("SCENEBOT_DOMAIN");
}

TEST(TransportConfig, ValidateRejectsEachBadField) {
  auto bad = [](auto mutate) {
    st::TransportConfig c;
    mutate(c);
    EXPECT_THROW(c.validate(), std::invalid_argument);
  };
  bad([](auto& c) { c.domain_id = -1; });
  bad([](auto& c) { c.domain_id = 233; });
  bad([](auto& c) { c.peers.clear(); });
  bad([](auto& c) { c.socket_buffer_bytes = 1000; });
  bad([](auto& c) { c.max_participants = 0; });
  bad([](auto& c) { c.announce_period = 1ms; });
  EXPECT_NO_THROW(st::TransportConfig{}.validate());
}

namespace {
std::string write_temp(const std::string& text) {
  char path[] = "/tmp/scenebot_cfg_XXXXXX";
  const int fd = mkstemp(path);
  close(fd);
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(TransportYaml, ReadsEveryField) {
  const auto path = write_temp(
      "transport:\n  vendor: fastdds\n  domain_id: 7\n  peers: [127.0.0.1, 127.0.0.2]\n"
      "  socket_buffer_bytes: 1048576\n  max_participants: 16\n  announce_period_ms: 250\n");
  const auto node = scenebot::config::load_yaml_file(path);
  const auto c = scenebot::config::transport_from_yaml(node["transport"], path);
  EXPECT_EQ(c.vendor, st::Vendor::kFastDds);
  EXPECT_EQ(c.domain_id, 7);
  EXPECT_EQ(c.peers.size(), 2u);
  EXPECT_EQ(c.socket_buffer_bytes, 1048576);
  EXPECT_EQ(c.max_participants, 16);
  EXPECT_EQ(c.announce_period, 250ms);
}

TEST(TransportYaml, ErrorsNameFileLineAndField) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    const auto path = write_temp(text);
    try {
      const auto node = scenebot::config::load_yaml_file(path);
      scenebot::config::transport_from_yaml(node["transport"], path);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const scenebot::config::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("transport:\n  vendor: opendds\n", ":2: field 'transport.vendor'");
  expect_error("transport:\n  domain_id: lots\n", ":2: field 'transport.domain_id': expected an integer");
  expect_error("transport:\n  multicast: often\n", ":2: field 'transport.multicast': expected true or false");
  expect_error("transport:\n  peers: [[1]]\n", ":2: field 'transport.peers': expected a list of addresses");
  expect_error("transport:\n  domain_id: 999\n", "transport.domain_id");
  expect_error("transport:\n  colour: blue\n", "unknown field 'transport.colour'");
  expect_error("transport: [1, 2\n", ":");  // syntax error
  EXPECT_THROW(scenebot::config::load_yaml_file("/nonexistent/scenebot.yaml"), scenebot::config::ConfigError);
}

// Same-process delivery through each backend: sample count and content, callback and polling.
class InProcess : public testing::TestWithParam<st::Vendor> {};

TEST_P(InProcess, CallbackAndTakeLatestDeliverEverySample) {
  st::TransportConfig config;
  config.vendor = GetParam();
  config.domain_id = GetParam() == st::Vendor::kFastDds ? 201 : 202;
  auto p = st::Participant::create(config);
  std::atomic<int> calls{0};
  std::atomic<std::uint64_t> last_seq{0};
  st::Subscriber<scenebot::msg::JointTargets> cb(*p, scenebot::topics::kJointTargets, st::Qos::command(32),
                                                 [&](const scenebot::msg::JointTargets& t) {
                                                   ++calls;
                                                   last_seq = t.seq;
                                                 });
  st::Subscriber<scenebot::msg::JointTargets> poll(*p, scenebot::topics::kJointTargets, st::Qos::command(32));
  st::Publisher<scenebot::msg::JointTargets> pub(*p, scenebot::topics::kJointTargets, st::Qos::command(32));
  ASSERT_TRUE(pub.wait_for_subscribers(2, 5s));
  ASSERT_TRUE(cb.wait_for_publishers(1, 5s));
  for (std::uint64_t i = 1; i <= 20; ++i) {
    scenebot::msg::JointTargets t;
    t.seq = i;
    t.q[28] = 0.5f * float(i);
    ASSERT_TRUE(pub.publish(t));
  }
  EXPECT_TRUE(st::detail::wait_until([&] { return calls.load() == 20; }, 5s)) << calls.load();
  EXPECT_EQ(last_seq.load(), 20u);
  scenebot::msg::JointTargets latest;
  ASSERT_TRUE(poll.take_latest(latest));
  EXPECT_EQ(latest.seq, 20u);
  EXPECT_EQ(latest.q[28], 10.0f);
  EXPECT_FALSE(poll.take_latest(latest));  // nothing new
  EXPECT_EQ(pub.published(), 20u);
}

TEST_P(InProcess, TopicCannotCarryTwoTypes) {
  st::TransportConfig config;
  config.vendor = GetParam();
  config.domain_id = GetParam() == st::Vendor::kFastDds ? 203 : 204;
  auto p = st::Participant::create(config);
  st::Publisher<scenebot::msg::RootState> a(*p, "rt/scenebot/x", st::Qos::sensor());
  EXPECT_THROW((st::Publisher<scenebot::msg::Imu>(*p, "rt/scenebot/x", st::Qos::sensor())), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Vendors, InProcess, testing::ValuesIn(st::available_vendors()),
                         [](const auto& p) { return std::string(st::to_string(p.param)); });

TEST(Topic, NamesOutsideTheCommonCharacterSetAreRefusedByName) {
  EXPECT_NO_THROW(st::detail::checked_topic("rt/scenebot/root_state"));
  for (const char* bad : {"", "/rt/x", "rt/my-topic", "rt/a.b", "rt/a b"}) {
    try {
      st::detail::checked_topic(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos);
    }
  }
}
