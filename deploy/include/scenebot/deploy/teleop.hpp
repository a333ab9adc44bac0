#pragma once
// The operator's teleop (`scenebot teleop`, docs/ROBOT_SERVICE.md "The operator's teleop"): its keys,
// and what it knows of the robot bridge from the bridge's heartbeat (rt/scenebot/health, service
// "robot"). Two pieces:
//   - CommandTracker: pure, no DDS, no clock reads: an e-stop, e-stop clear or arm waits for the
//     bridge's heartbeat to show its effect, is re-sent when it does not within 200 ms and reported
//     NOT CONFIRMED;
//   - TeleopSession: the keys on the wire (the function the terminal loop calls for each key) and the
//     live view of the bridge.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/core/config.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::deploy {

/// Steady-clock time since its epoch (the caller reads the clock; nothing here does).
using TeleopTime = std::chrono::nanoseconds;

/// The robot bridge's heartbeat, read: Health_.detail is "STATE; fault F; e-stop engaged|clear; ...;
/// last command C" (robot_service/src/robot_main.cpp).
struct BridgeReport {
  std::string state;          ///< ZERO_TORQUE, RAMP, HOLD, ACTIVE or DAMPING
  std::string fault;          ///< "none", "e-stop", "target timeout", ...
  bool estop_engaged = false;
  std::string last_command;   ///< "arm from teleop#3: refused: e-stop engaged"; empty from an older bridge
  bool finalized = false;     ///< Health_.state 4: the bridge has stopped
  std::uint32_t pid = 0;
};

/// The report in a bridge's heartbeat; empty for any other service's, or a detail that does not
/// begin with a safety state and name the e-stop latch.
std::optional<BridgeReport> parse_bridge_report(const msg::Health& health);

/// What the operator asked the bridge for, among the requests the bridge's heartbeat confirms.
enum class Request : std::uint8_t { kEStop, kClearEStop, kArm };
/// "E-STOP", "E-STOP CLEAR", "ARM".
const char* to_string(Request request);

/// One change of a request's fate, for the operator's screen.
struct Outcome {
  enum class Kind : std::uint8_t {
    kConfirmed,     ///< the bridge's heartbeat shows its effect
    kRefused,       ///< the bridge heard it and refused it (an arm while the e-stop is engaged, ...)
    kNotConfirmed,  ///< nothing showed its effect within the confirmation time: re-sent now
    kGivenUp,       ///< not confirmed, not re-sent any more
  };
  Request request;
  Kind kind;
  std::chrono::nanoseconds since_first_send;  ///< from the key to this outcome
  int sends;                                  ///< times it has been sent, this one included
  std::string detail;                         ///< a refusal's reason ("e-stop engaged")
  std::string source;                         ///< the EStop_ source it carries ("teleop#3")
};

/// E-stops, e-stop clears and arms waiting for the bridge's heartbeat. Confirmed by the first report
/// heard after the request was sent that shows its effect: e-stop: DAMPING with the e-stop engaged;
/// clear: the e-stop clear; arm: RAMP, HOLD or ACTIVE. An arm is refused when the report's last
/// command is that arm's ("arm from SOURCE: refused: ..."). Not confirmed within `confirm_within`
/// of its last send: re-sent (kNotConfirmed). An e-stop is re-sent until confirmed or superseded by a
/// clear, whether a bridge is matched or not (a stop sent to no one is never assumed to have
/// arrived); an arm or a clear only while a bridge is matched and at most `max_sends` times in all,
/// then given up (an arm never reaches a bridge the operator did not see). A new e-stop supersedes a
/// pending arm and clear; a clear supersedes a pending e-stop; a disarm supersedes a pending arm.
class CommandTracker final {
 public:
  /// Throws std::invalid_argument for confirm_within <= 0 or max_sends < 1.
  explicit CommandTracker(std::chrono::nanoseconds confirm_within = std::chrono::milliseconds(200), int max_sends = 3);

  /// `request` was sent at `now`, first time, under `source` (the EStop_ source it carried).
  void sent(Request request, const std::string& source, TeleopTime now);
  /// A disarm was sent: a pending arm is dropped (not counted as unconfirmed).
  void disarmed();
  /// A bridge report heard at `heard`: the requests it confirms or refuses.
  std::vector<Outcome> heard(const BridgeReport& report, TeleopTime heard);
  /// At `now`: the requests past their confirmation time (re-send those of kind kNotConfirmed).
  std::vector<Outcome> poll(TeleopTime now, bool bridge_matched);

  bool pending(Request request) const;
  bool any_pending() const;
  /// Requests that ended given up or superseded without a confirmation.
  int unconfirmed() const { return unconfirmed_; }

 private:
  struct Pending {
    Request request;
    std::string source;
    TeleopTime first_sent, last_sent;
    int sends;
  };
  void drop(Request request, bool count_unconfirmed);
  std::chrono::nanoseconds confirm_within_;
  int max_sends_;
  std::vector<Pending> pending_;
  int unconfirmed_ = 0;
};

/// What the teleop shows of the bridge.
struct BridgeView {
  bool matched = false;               ///< a bridge heartbeat heard within 1.5 s and the e-stop reader matched
  std::optional<BridgeReport> report;  ///< the newest report heard
  std::chrono::nanoseconds since_heard{0};
};

/// The teleop on the wire: contact labels to the reference streamer (rt/scenebot/contact_command),
/// arm / active / disarm (rt/scenebot/arm) and the e-stop (rt/scenebot/estop) to the bridge, and the
/// bridge's heartbeat. Every line for the operator goes to `print`. Not thread-safe: one thread calls
/// key() and poll().
class TeleopSession final {
 public:
  /// Creates the participant and endpoints (throws as Participant::create).
  TeleopSession(const config::TransportChoice& transport, std::string source, std::function<void(const std::string&)> print);
  ~TeleopSession();
  TeleopSession(const TeleopSession&) = delete;
  TeleopSession& operator=(const TeleopSession&) = delete;

  /// What a key does (the keys of `scenebot teleop --help`); false for q (quit). Unknown keys do nothing.
  bool key(int ch);
  /// The bridge view's changes, confirmations and re-sends; call every few milliseconds.
  void poll();
  BridgeView bridge() const;
  /// "no robot bridge on domain N (vendor V)".
  std::string no_bridge_text() const;
  const CommandTracker& tracker() const { return tracker_; }
  int sent() const { return sent_; }

 private:
  struct Wire;
  void send_estop(bool engage);
  void send_operator(const char* word);
  std::string status_line(const BridgeView& v) const;
  std::string next_source();
  config::TransportChoice transport_;
  std::string source_;
  std::function<void(const std::string&)> print_;
  std::unique_ptr<Wire> wire_;
  CommandTracker tracker_;
  std::array<std::uint8_t, 10> labels_{};
  int sent_ = 0;
  int requests_ = 0;
  TeleopTime started_{};
  bool ever_matched_ = false;
  std::string last_status_;
  std::chrono::nanoseconds last_loud_{0};
};

}  // namespace scenebot::deploy
