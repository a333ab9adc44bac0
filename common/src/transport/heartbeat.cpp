#include "scenebot/transport/heartbeat.hpp"

#include <unistd.h>

#include "scenebot/transport/topics.hpp"

namespace scenebot::transport {

std::string_view to_string(Lifecycle state) {
  switch (state) {
    case Lifecycle::kUnconfigured:
      return "configuring";
    case Lifecycle::kInactive:
      return "waiting";
    case Lifecycle::kActive:
      return "active";
    case Lifecycle::kError:
      return "error";
    case Lifecycle::kFinalized:
      return "finalized";
  }
  return "?";
}

Heartbeat::Heartbeat(Participant& participant, std::string service, std::chrono::milliseconds period)
    : publisher_(participant, topics::kHealth, Qos::latched(1)), service_(std::move(service)), period_(period) {}

void Heartbeat::update(Lifecycle state, const std::string& detail) {
  if (state != state_ || std::chrono::steady_clock::now() - last_ >= period_) publish_now(state, detail);
}

void Heartbeat::finish(const std::string& detail) { publish_now(Lifecycle::kFinalized, detail); }

void Heartbeat::publish_now(Lifecycle state, const std::string& detail) {
  msg::Health h;
  h.stamp_ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
  h.service = service_;
  h.pid = static_cast<std::uint32_t>(::getpid());
  h.state = static_cast<std::uint8_t>(state);
  h.seq = ++seq_;
  h.detail = detail;
  publisher_.publish(h);
  state_ = state;
  last_ = std::chrono::steady_clock::now();
}

}  // namespace scenebot::transport
