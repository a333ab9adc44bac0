// The teleop's view of the robot bridge, in process and without DDS: the bridge's heartbeat read
// (parse_bridge_report), and the confirmation of e-stops, clears and arms (CommandTracker) driven to
// the nanosecond: confirmed by the first heartbeat that shows the effect, re-sent at exactly 200 ms,
// an e-stop re-sent until confirmed, an arm given up after 3 sends or at once without a bridge.
#include <gtest/gtest.h>

#include "scenebot/deploy/teleop.hpp"

using namespace std::chrono_literals;
namespace sd = scenebot::deploy;
using Kind = sd::Outcome::Kind;

namespace {

scenebot::msg::Health beat(const std::string& detail, const std::string& service = "robot", std::uint8_t state = 1) {
  scenebot::msg::Health h;
  h.service = service;
  h.pid = 42;
  h.state = state;
  h.detail = detail;
  return h;
}

sd::BridgeReport report(const std::string& state, bool estop, const std::string& last = "") {
  sd::BridgeReport r;
  r.state = state;
  r.fault = estop ? "e-stop" : "none";
  r.estop_engaged = estop;
  r.last_command = last;
  return r;
}

constexpr sd::TeleopTime t0 = 1000s;

}  // namespace

TEST(BridgeReport, ReadsTheBridgesHeartbeat) {
  const auto r = sd::parse_bridge_report(
      beat("DAMPING; fault e-stop; e-stop engaged; lowstate 10, bad crc 0, bad value 0; targets 5, non-finite 0; lowcmd 20; "
           "last command arm from teleop#3: refused: e-stop engaged"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->state, "DAMPING");
  EXPECT_EQ(r->fault, "e-stop");
  EXPECT_TRUE(r->estop_engaged);
  EXPECT_EQ(r->last_command, "arm from teleop#3: refused: e-stop engaged");
  EXPECT_EQ(r->pid, 42u);
  EXPECT_FALSE(r->finalized);
  // an older bridge (no last command), and its last beat
  const auto old = sd::parse_bridge_report(beat("ACTIVE; fault none; e-stop clear; lowcmd 3", "robot", 4));
  ASSERT_TRUE(old);
  EXPECT_EQ(old->state, "ACTIVE");
  EXPECT_FALSE(old->estop_engaged);
  EXPECT_EQ(old->last_command, "");
  EXPECT_TRUE(old->finalized);
}

TEST(BridgeReport, OtherServicesAndOtherDetailsAreNotABridge) {
  EXPECT_FALSE(sd::parse_bridge_report(beat("DAMPING; fault e-stop; e-stop engaged", "sim")));
  EXPECT_FALSE(sd::parse_bridge_report(beat("t 1.0 s, lowcmd 3")));
  EXPECT_FALSE(sd::parse_bridge_report(beat("")));
  EXPECT_FALSE(sd::parse_bridge_report(beat("HOLD; fault none")));  // no e-stop latch named
  EXPECT_FALSE(sd::parse_bridge_report(beat("HOLDING; fault none; e-stop clear")));
}

TEST(CommandTracker, BadSettingsThrow) {
  EXPECT_THROW(sd::CommandTracker(0ms), std::invalid_argument);
  EXPECT_THROW(sd::CommandTracker(-1ms), std::invalid_argument);
  EXPECT_THROW(sd::CommandTracker(200ms, 0), std::invalid_argument);
}

TEST(CommandTracker, EStopIsConfirmedByTheFirstHeartbeatShowingDampingAndTheLatch) {
  sd::CommandTracker t;
  t.sent(sd::Request::kEStop, "teleop#1", t0);
  // heard before the key: not a confirmation; heard after but still ACTIVE: none either
  EXPECT_TRUE(t.heard(report("DAMPING", true), t0 - 1ns).empty());
  EXPECT_TRUE(t.heard(report("ACTIVE", false), t0 + 1ms).empty());
  EXPECT_TRUE(t.heard(report("DAMPING", false), t0 + 2ms).empty()) << "damping without the latch is another fault";
  const auto out = t.heard(report("DAMPING", true), t0 + 3ms);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kConfirmed);
  EXPECT_EQ(out[0].since_first_send, 3ms);
  EXPECT_EQ(out[0].sends, 1);
  EXPECT_FALSE(t.any_pending());
  EXPECT_TRUE(t.poll(t0 + 1s, true).empty());
  EXPECT_EQ(t.unconfirmed(), 0);
}

TEST(CommandTracker, UnconfirmedEStopIsResentEvery200msUntilConfirmedBridgeOrNot) {
  sd::CommandTracker t;
  t.sent(sd::Request::kEStop, "teleop#1", t0);
  EXPECT_TRUE(t.poll(t0 + 200ms - 1ns, false).empty());
  auto out = t.poll(t0 + 200ms, false);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kNotConfirmed);
  EXPECT_EQ(out[0].sends, 2);
  EXPECT_EQ(out[0].source, "teleop#1");
  for (int i = 3; i <= 20; ++i) {  // no bridge for 4 s: still re-sent, never given up
    EXPECT_TRUE(t.poll(t0 + (i - 1) * 200ms - 1ns, false).empty());
    out = t.poll(t0 + (i - 1) * 200ms, false);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].kind, Kind::kNotConfirmed);
    EXPECT_EQ(out[0].sends, i);
  }
  out = t.heard(report("DAMPING", true), t0 + 3900ms);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kConfirmed);
  EXPECT_EQ(out[0].sends, 20);
  EXPECT_EQ(out[0].since_first_send, 3900ms);
  EXPECT_EQ(t.unconfirmed(), 0);
}

TEST(CommandTracker, ArmIsConfirmedByRampOrRefusedByItsOwnLastCommand) {
  sd::CommandTracker t;
  t.sent(sd::Request::kArm, "teleop#4", t0);
  EXPECT_TRUE(t.heard(report("DAMPING", false, "arm from teleop#3: refused: e-stop engaged"), t0 + 1ms).empty())
      << "another arm's refusal";
  auto out = t.heard(report("RAMP", false, "arm from teleop#4: accepted"), t0 + 2ms);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kConfirmed);

  t.sent(sd::Request::kArm, "teleop#5", t0 + 1s);
  out = t.heard(report("DAMPING", true, "arm from teleop#5: refused: e-stop engaged"), t0 + 1s + 4ms);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kRefused);
  EXPECT_EQ(out[0].detail, "e-stop engaged");
  EXPECT_FALSE(t.any_pending());
}

TEST(CommandTracker, ArmIsResentOnlyToAMatchedBridgeAndAtMostThreeTimes) {
  sd::CommandTracker t;
  t.sent(sd::Request::kArm, "teleop#1", t0);
  auto out = t.poll(t0 + 200ms, true);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kNotConfirmed);
  out = t.poll(t0 + 400ms, true);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].sends, 3);
  out = t.poll(t0 + 600ms, true);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kGivenUp);
  EXPECT_EQ(out[0].sends, 3);
  EXPECT_EQ(t.unconfirmed(), 1);
  // no bridge matched: not re-sent at all, given up at 200 ms
  t.sent(sd::Request::kArm, "teleop#2", t0 + 1s);
  out = t.poll(t0 + 1200ms, false);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::kGivenUp);
  EXPECT_EQ(out[0].sends, 1);
  EXPECT_EQ(t.unconfirmed(), 2);
  // and a heartbeat after that confirms nothing
  EXPECT_TRUE(t.heard(report("RAMP", false), t0 + 1300ms).empty());
}

TEST(CommandTracker, EStopSupersedesArmAndClearClearSupersedesEStopDisarmDropsArm) {
  sd::CommandTracker t;
  t.sent(sd::Request::kArm, "teleop#1", t0);
  t.sent(sd::Request::kEStop, "teleop#2", t0 + 1ms);
  EXPECT_FALSE(t.pending(sd::Request::kArm));
  EXPECT_TRUE(t.pending(sd::Request::kEStop));
  t.sent(sd::Request::kClearEStop, "teleop#3", t0 + 2ms);
  EXPECT_FALSE(t.pending(sd::Request::kEStop));
  EXPECT_TRUE(t.pending(sd::Request::kClearEStop));
  auto out = t.heard(report("DAMPING", false, "e-stop clear from teleop#3"), t0 + 5ms);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].request, sd::Request::kClearEStop);
  EXPECT_EQ(out[0].kind, Kind::kConfirmed);
  t.sent(sd::Request::kArm, "teleop#4", t0 + 10ms);
  t.disarmed();
  EXPECT_FALSE(t.any_pending());
  EXPECT_EQ(t.unconfirmed(), 0) << "superseded is not unconfirmed";
  // a finalized bridge's last beat confirms nothing
  t.sent(sd::Request::kEStop, "teleop#5", t0 + 20ms);
  auto last = report("DAMPING", true);
  last.finalized = true;
  EXPECT_TRUE(t.heard(last, t0 + 21ms).empty());
  EXPECT_TRUE(t.pending(sd::Request::kEStop));
}
