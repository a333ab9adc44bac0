#pragma once
// A trained policy on its clips, deterministically (the action mean, no exploration noise), from
// the clip's first frame to its end or the first termination: how long it survives and how well it
// tracks. `scenebot play POLICY CONFIG` prints this; the demo runs it on the committed policy.

#include <string>
#include <vector>

#include "scenebot/control/policy.hpp"
#include "scenebot/rl/rollout.hpp"

namespace scenebot::rl {

struct PlayResult {
  std::string clip;
  double duration_s = 0;     ///< the clip's length
  double survived_s = 0;     ///< until the end or the termination
  std::string ended_by;      ///< "clip end", "fall", "contact mismatch"
  double mean_reward = 0;    ///< per step (Table 2 terms, unscaled)
  double body_error_m = 0;   ///< mean over steps of the mean tracked-body position error, root frame
  double joint_error_rad = 0;  ///< mean absolute joint-angle error over steps and joints
  double root_error_m = 0;   ///< mean global root position error
  double max_root_error_m = 0;
  std::vector<double> time_s, pelvis_height_m, reference_height_m, body_error_per_step_m;
};

/// Throws std::invalid_argument when the policy's layout does not fit the environment config.
PlayResult play(const Clip& clip, const control::Policy& policy, const EnvConfig& env, int start_frame = 0);

}  // namespace scenebot::rl
