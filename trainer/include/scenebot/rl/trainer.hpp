#pragma once
// `scenebot train CONFIG`: the PPO learner. Rollouts run in-process on threads (workers: 0) or in
// scenebot-worker processes anywhere on the DDS domain (workers: N). Writes, in the config's
// output folder: checkpoint.pt (atomic; resumes exactly), policy.safetensors (the exported
// actor, see common/control/policy.hpp), metrics.csv (one row per iteration) and curves.png.
// No libtorch in this header.

#include <atomic>
#include <string>

#include "scenebot/rl/config.hpp"

namespace scenebot::rl {

struct TrainOptions {
  bool resume = true;        ///< continue from output/checkpoint.pt when it exists
  int max_iterations = 0;    ///< > 0: stop after this many iterations in this call (smoke tests)
  bool progress = true;      ///< a progress bar on a terminal
  const std::atomic<bool>* stop = nullptr;  ///< set (e.g. by SIGINT): checkpoint and return
};

struct TrainSummary {
  int first_iteration = 0;   ///< where this call started (> 0 after a resume)
  int iteration = 0;         ///< iterations done in all, after this call
  double first_mean_reward = 0, last_mean_reward = 0;  ///< per step, of this call's first / last iteration
  double last_success = 0;   ///< share of the last iteration's episodes that reached the clip end
  std::string policy_path, checkpoint_path, metrics_path;
};

/// Throws config::ConfigError / std::runtime_error naming the file or field on bad input; never
/// replaces a good checkpoint with a non-finite one.
TrainSummary train(const TrainConfig& config, const TrainOptions& options = {});

}  // namespace scenebot::rl
