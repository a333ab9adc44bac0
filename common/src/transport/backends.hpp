#pragma once
// Private to common/: each vendor's ParticipantImpl factory, compiled only when its backend is on.

#include <memory>

#include "scenebot/transport/transport.hpp"

namespace scenebot::transport::detail {
std::unique_ptr<ParticipantImpl> make_fastdds_participant(const TransportConfig& config);
std::unique_ptr<ParticipantImpl> make_cyclonedds_participant(const TransportConfig& config);
}  // namespace scenebot::transport::detail
