#pragma once
// N tracking environments stepped together on a pool of threads. Each environment owns its
// MuJoCo data and its own reference, so the results do not depend on the thread count or on
// scheduling: a run is deterministic for its inputs.

#include <functional>
#include <memory>
#include <vector>

#include "scenebot/core/thread_pool.hpp"
#include "scenebot/sim/tracking_env.hpp"

namespace scenebot::sim {

class VectorEnv final {
 public:
  /// `make(i)` builds environment i; `threads` workers (>= 1) step them.
  VectorEnv(int count, const std::function<std::unique_ptr<TrackingEnv>(int)>& make, int threads);
  VectorEnv(const VectorEnv&) = delete;
  VectorEnv& operator=(const VectorEnv&) = delete;

  int size() const { return static_cast<int>(envs_.size()); }
  TrackingEnv& env(int i) { return *envs_[static_cast<std::size_t>(i)]; }
  /// Steps every environment with its row of `actions` (size() x 29, row-major); an environment
  /// whose episode ended is reset to `reset_frame` after its result is recorded.
  const std::vector<StepResult>& step(const std::vector<float>& actions, int reset_frame = 0);

 private:
  std::vector<std::unique_ptr<TrackingEnv>> envs_;
  std::vector<StepResult> results_;
  core::ThreadPool pool_;
};

}  // namespace scenebot::sim
