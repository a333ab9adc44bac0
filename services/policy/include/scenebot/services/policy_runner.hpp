#pragma once
// The deployed policy's control step, without DDS: robot state + reference frame -> the same
// observation the simulator builds (common/control/observation.hpp's table and code) -> the
// exported actor on Eigen -> joint targets q* = q_default + action_scale * a with the training
// gains. A non-finite input or output yields no targets (the robot bridge's watchdog then damps).

#include <array>
#include <vector>

#include "scenebot/control/observation.hpp"
#include "scenebot/control/policy.hpp"
#include "scenebot/msg/scenebot.hpp"

namespace scenebot::services {

/// The policy's view of the robot from the bridge's joint state and the fusion's root state.
control::RobotState robot_state(const msg::JointState& joints, const msg::RootState& root);

class PolicyRunner final {
 public:
  explicit PolicyRunner(control::Policy policy);
  /// One 50 Hz step. Returns false, leaving `out` as it was, when the observation or the action
  /// is not finite. Allocates nothing and throws nothing (the buffers are sized here at start-up).
  bool step(const control::RobotState& state, const msg::ReferenceFrame& reference, msg::JointTargets& out) noexcept;
  /// Forgets the previous action (a new episode: after re-arming).
  void reset();
  const control::Policy& policy() const { return policy_; }

 private:
  control::Policy policy_;
  control::Layout layout_;
  std::vector<float> observation_, action_, previous_;
  control::Mlp::Workspace workspace_;
};

}  // namespace scenebot::services
