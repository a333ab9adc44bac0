#pragma once
// Rollout batches and policies on the wire (TrajectoryBatch_, PolicyWeights_): the learner and
// scenebot-worker share these conversions.

#include <string>

#include "scenebot/control/policy.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/rl/rollout.hpp"

namespace scenebot::rl {

msg::TrajectoryBatch to_message(const Batch& batch, const std::string& worker, std::uint64_t iteration);
/// Throws std::runtime_error naming the worker when the sizes do not agree with the header.
Batch from_message(const msg::TrajectoryBatch& message);

msg::PolicyWeights weights_message(const control::Policy& policy, std::uint32_t version);
control::Policy policy_from_message(const msg::PolicyWeights& message);

}  // namespace scenebot::rl
