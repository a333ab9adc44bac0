#include "scenebot/rl/wire.hpp"

#include <stdexcept>

namespace scenebot::rl {

msg::TrajectoryBatch to_message(const Batch& b, const std::string& worker, std::uint64_t iteration) {
  msg::TrajectoryBatch m;
  m.worker = worker;
  m.iteration = iteration;
  m.policy_version = b.policy_version;
  m.num_envs = static_cast<std::uint32_t>(b.num_envs);
  m.num_steps = static_cast<std::uint32_t>(b.num_steps);
  m.obs_dim = static_cast<std::uint32_t>(b.obs_dim);
  m.privileged_dim = static_cast<std::uint32_t>(b.priv_dim);
  m.act_dim = static_cast<std::uint32_t>(b.act_dim);
  m.observations = b.obs;
  m.privileged = b.priv;
  m.actions = b.actions;
  m.log_probs = b.log_probs;
  m.rewards = b.rewards;
  m.dones = b.dones;
  m.last_observations = b.last_obs;
  m.last_privileged = b.last_priv;
  m.reward_term_sums.assign(b.term_sums.begin(), b.term_sums.end());
  m.episodes = static_cast<std::uint32_t>(b.episodes);
  m.clip_ends = static_cast<std::uint32_t>(b.clip_ends);
  m.episode_length_sum = b.episode_length_sum;
  return m;
}

Batch from_message(const msg::TrajectoryBatch& m) {
  Batch b;
  b.num_envs = static_cast<int>(m.num_envs);
  b.num_steps = static_cast<int>(m.num_steps);
  b.obs_dim = static_cast<int>(m.obs_dim);
  b.priv_dim = static_cast<int>(m.privileged_dim);
  b.act_dim = static_cast<int>(m.act_dim);
  b.policy_version = m.policy_version;
  const std::size_t n = b.samples(), envs = m.num_envs;
  const auto check = [&](const char* field, std::size_t have, std::size_t want) {
    if (have != want) {
      throw std::runtime_error("batch from worker '" + m.worker + "': " + field + " has " + std::to_string(have) +
                               " values, the header says " + std::to_string(want));
    }
  };
  check("observations", m.observations.size(), n * m.obs_dim);
  check("privileged", m.privileged.size(), n * m.privileged_dim);
  check("actions", m.actions.size(), n * m.act_dim);
  check("log_probs", m.log_probs.size(), n);
  check("rewards", m.rewards.size(), n);
  check("dones", m.dones.size(), n);
  check("last_observations", m.last_observations.size(), envs * m.obs_dim);
  check("last_privileged", m.last_privileged.size(), envs * m.privileged_dim);
  check("reward_term_sums", m.reward_term_sums.size(), b.term_sums.size());
  b.obs = m.observations;
  b.priv = m.privileged;
  b.actions = m.actions;
  b.log_probs = m.log_probs;
  b.rewards = m.rewards;
  b.dones = m.dones;
  b.last_obs = m.last_observations;
  b.last_priv = m.last_privileged;
  std::copy(m.reward_term_sums.begin(), m.reward_term_sums.end(), b.term_sums.begin());
  b.episodes = static_cast<int>(m.episodes);
  b.clip_ends = static_cast<int>(m.clip_ends);
  b.episode_length_sum = m.episode_length_sum;
  return b;
}

msg::PolicyWeights weights_message(const control::Policy& policy, std::uint32_t version) {
  msg::PolicyWeights m;
  m.version = version;
  m.layout_version = static_cast<std::uint32_t>(policy.layout().version());
  m.format = "safetensors";
  m.blob = policy.to_safetensors().serialize();
  return m;
}

control::Policy policy_from_message(const msg::PolicyWeights& m) {
  const std::string source = "policy weights v" + std::to_string(m.version);
  if (m.format != "safetensors") throw std::runtime_error(source + ": format '" + m.format + "', not safetensors");
  return control::Policy::from_safetensors(control::SafeTensors::parse(m.blob, source), source);
}

}  // namespace scenebot::rl
