#include "scenebot/sim/vector_env.hpp"

#include <stdexcept>

namespace scenebot::sim {

VectorEnv::VectorEnv(int count, const std::function<std::unique_ptr<TrackingEnv>(int)>& make, int threads)
    : pool_(threads) {
  if (count < 1) throw std::invalid_argument("VectorEnv: count must be at least 1");
  for (int i = 0; i < count; ++i) envs_.push_back(make(i));
  results_.resize(envs_.size());
}

const std::vector<StepResult>& VectorEnv::step(const std::vector<float>& actions, int reset_frame) {
  if (actions.size() != envs_.size() * robot::g1::kNumJoints) {
    throw std::invalid_argument("VectorEnv::step: " + std::to_string(actions.size()) + " actions for " +
                                std::to_string(envs_.size()) + " environments x 29");
  }
  pool_.parallel_for(size(), [&](int i) {
    const auto k = static_cast<std::size_t>(i);
    const std::span<const float> row(actions.data() + k * robot::g1::kNumJoints, robot::g1::kNumJoints);
    results_[k] = envs_[k]->step(row);
    if (results_[k].termination != Termination::kNone) envs_[k]->reset(reset_frame);
  });
  return results_;
}

}  // namespace scenebot::sim
