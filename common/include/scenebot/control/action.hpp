#pragma once
// How a policy's action becomes joint PD targets: one rule for the training environment and the
// deployed policy service, recorded in the policy file (metadata "action_rule") so a policy is
// always run the way it was trained.
//
//   default_offset    q* = q_default + scale * a   (BeyondMimic's; a zero action holds the default pose)
//   reference_offset  q* = q_ref + scale * a       (a zero action is PD tracking of the reference)
//
// scale = robot::g1::action_scale (0.25 tau_max / kp per joint); PD gains robot::g1::training_kp/kd.

#include <cstddef>
#include <optional>
#include <type_traits>
#include <string_view>

#include "scenebot/robot/g1.hpp"

namespace scenebot::control {

enum class ActionRule { kDefaultOffset, kReferenceOffset };

constexpr std::string_view action_rule_name(ActionRule rule) {
  return rule == ActionRule::kReferenceOffset ? "reference_offset" : "default_offset";
}
constexpr std::optional<ActionRule> parse_action_rule(std::string_view name) {
  if (name == "default_offset") return ActionRule::kDefaultOffset;
  if (name == "reference_offset") return ActionRule::kReferenceOffset;
  return std::nullopt;
}

/// The PD target of joint `j` for action value `a`; `reference_q` is the reference's angle of that
/// joint at the frame the action steps toward (read only by reference_offset).
constexpr double action_to_target(ActionRule rule, std::size_t j, double a, double reference_q) {
  const double base = rule == ActionRule::kReferenceOffset ? reference_q : robot::g1::kJoints[j].default_rad;
  return base + robot::g1::action_scale(j) * a;
}

/// All 29 targets at once (`action`, `reference_q` and `q_out` of 29 values).
template <class Action, class Reference, class Out>
void action_to_targets(ActionRule rule, const Action& action, const Reference& reference_q, Out& q_out) {
  for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
    q_out[j] = static_cast<std::remove_reference_t<decltype(q_out[j])>>(
        action_to_target(rule, j, static_cast<double>(action[j]), static_cast<double>(reference_q[j])));
  }
}

}  // namespace scenebot::control
