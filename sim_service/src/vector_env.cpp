#include "scenebot/sim/vector_env.hpp"

#include <stdexcept>

namespace scenebot::sim {

VectorEnv::VectorEnv(int count, const std::function<std::unique_ptr<TrackingEnv>(int)>& make, int threads) {
  if (count < 1 || threads < 1) throw std::invalid_argument("VectorEnv: count and threads must be at least 1");
  for (int i = 0; i < count; ++i) envs_.push_back(make(i));
  results_.resize(envs_.size());
  for (int t = 0; t < threads; ++t) threads_.emplace_back([this, t] { worker(t); });
}

VectorEnv::~VectorEnv() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& t : threads_) t.join();
}

const std::vector<StepResult>& VectorEnv::step(const std::vector<float>& actions, int reset_frame) {
  if (actions.size() != envs_.size() * robot::g1::kNumJoints) {
    throw std::invalid_argument("VectorEnv::step: " + std::to_string(actions.size()) + " actions for " +
                                std::to_string(envs_.size()) + " environments x 29");
  }
  std::unique_lock lock(mutex_);
  actions_ = &actions;
  reset_frame_ = reset_frame;
  pending_ = static_cast<int>(threads_.size());
  ++generation_;
  start_.notify_all();
  done_.wait(lock, [this] { return pending_ == 0; });
  return results_;
}

void VectorEnv::worker(int index) {
  long seen = 0;
  while (true) {
    std::unique_lock lock(mutex_);
    start_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    const std::vector<float>& actions = *actions_;
    const int reset_frame = reset_frame_;
    const int stride = static_cast<int>(threads_.size());
    lock.unlock();
    // a fixed partition: environment i always runs on worker i % threads
    for (std::size_t i = static_cast<std::size_t>(index); i < envs_.size(); i += static_cast<std::size_t>(stride)) {
      const std::span<const float> row(actions.data() + i * robot::g1::kNumJoints, robot::g1::kNumJoints);
      results_[i] = envs_[i]->step(row);
      if (results_[i].termination != Termination::kNone) envs_[i]->reset(reset_frame);
    }
    lock.lock();
    if (--pending_ == 0) done_.notify_one();
  }
}

}  // namespace scenebot::sim
