#pragma once
// Every service's health heartbeat on rt/scenebot/health (Health_): its name, pid, lifecycle state
// and a one-line detail, every `period` and at once on a change of state. The launcher and the
// operator's tools watch these. Reliable and transient-local (depth 1): it matches best-effort and
// reliable monitors alike, and a monitor started later gets each service's current state at once.

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::transport {

/// Health_.state values (ROS 2 lifecycle's primary states).
enum class Lifecycle : std::uint8_t { kUnconfigured = 0, kInactive = 1, kActive = 2, kError = 3, kFinalized = 4 };

/// What a state means for a SceneBot service: "configuring" (unconfigured: reading its config,
/// creating its participant), "waiting" (inactive: an input is missing, or it was told to wait;
/// also its last beat before it stops, detail "stopping"), "active", "error", "finalized"; "?" for
/// a value outside the enum (a foreign writer).
std::string_view to_string(Lifecycle state);

class Heartbeat final {
 public:
  Heartbeat(Participant& participant, std::string service,
            std::chrono::milliseconds period = std::chrono::milliseconds(500));
  /// Publishes when the period has passed since the last beat or `state` changed.
  void update(Lifecycle state, const std::string& detail);
  /// A beat now, whatever the period.
  void publish_now(Lifecycle state, const std::string& detail);
  /// The last beat: kFinalized.
  void finish(const std::string& detail = "stopped");
  std::uint64_t beats() const { return seq_; }

 private:
  Publisher<msg::Health> publisher_;
  std::string service_;
  std::chrono::milliseconds period_;
  std::chrono::steady_clock::time_point last_{};
  Lifecycle state_ = Lifecycle::kUnconfigured;
  std::uint64_t seq_ = 0;
};

}  // namespace scenebot::transport
