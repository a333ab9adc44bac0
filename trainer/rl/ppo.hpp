#pragma once
// PPO on libtorch (private to trainer/rl: <torch/torch.h> is heavy, keep it out of other headers).
// Actor and critic MLPs with ELU, a state-independent log std, an asymmetric critic that also sees
// the privileged inputs, GAE, the clipped surrogate and clipped value loss, and a learning rate that
// adapts to a target KL (rsl_rl's schedule, as BeyondMimic uses it).

#include <torch/torch.h>

#include <random>
#include <string>

#include "scenebot/control/policy.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/rollout.hpp"

namespace scenebot::rl {

struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int obs_dim, int priv_dim, int act_dim, const std::vector<int>& hidden, double init_noise_std);
  torch::nn::Sequential actor{nullptr}, critic{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(ActorCritic);

struct UpdateStats {
  double value_loss = 0, surrogate = 0, entropy = 0, kl = 0, learning_rate = 0, noise_std = 0;
  double demonstration_error = 0;  ///< squared action error to the demonstrations (0 without them)
};

class Ppo final {
 public:
  Ppo(const PpoConfig& config, int obs_dim, int priv_dim, int act_dim, std::uint64_t seed);

  /// One PPO update on a batch collected with the current weights; `obs_norm` / `priv_norm` are the
  /// normalizers the batch was collected with (frozen for it). `distill`: the actor's loss is the
  /// mean squared error to the batch's teacher actions instead of the clipped surrogate (DAgger;
  /// UpdateStats::surrogate reports it), the noise is left as it is; the critic learns as in PPO.
  UpdateStats update(const Batch& batch, const RunningNormalizer& obs_norm, const RunningNormalizer& priv_norm,
                     bool distill = false);
  /// Keeps an expert's demonstrations in every PPO update (DAPG's behaviour-cloning term): each
  /// minibatch's actor loss adds `weight` times the mean squared error (summed over the actions)
  /// between the actor's mean and `expert` on as many demonstration states, drawn at random and
  /// normalized with the update's normalizer. `obs` holds obs_dim values per state, `expert`
  /// act_dim per state. A weight of 0 removes them.
  void keep_demonstrations(std::vector<float> obs, std::vector<float> expert, double weight);
  /// The actor with the observation normalizer, as the policy file and the workers use it.
  control::Policy export_policy(const RunningNormalizer& obs_norm, const control::Ablation& ablation,
                                control::ActionRule action_rule = control::ActionRule::kDefaultOffset,
                                int layout_version = control::Layout::kVersion) const;
  /// Network, optimizer, learning rate and minibatch generator into / from an archive.
  void save(torch::serialize::OutputArchive& archive) const;
  void load(torch::serialize::InputArchive& archive);
  /// The actor's weights and action noise from an exported policy (export_policy's inverse; its
  /// normalizer is the caller's); the critic and the optimizer stay. Throws std::invalid_argument
  /// naming the layer whose shape differs.
  void import_actor(const control::Policy& policy);
  /// Takes `source`'s weights (a network of the same hidden layers): input column j of this
  /// actor (and critic) takes source column `obs_columns[j]`, or zero weights where that is -1
  /// (so the networks compute what the source's did); the critic's privileged input k takes the
  /// source's `priv_columns[k]` likewise (empty: one to one, the same count). The optimizer goes on
  /// from the source's learning rate and Adam state, mapped the same way.
  void warm_start(const Ppo& source, const std::vector<std::int64_t>& obs_columns,
                  const std::vector<std::int64_t>& priv_columns = {});
  ActorCritic& model() { return model_; }
  double learning_rate() const { return learning_rate_; }
  /// False when any parameter is not finite (a diverged update: never checkpoint it).
  bool finite() const;

 private:
  torch::Tensor critic_input(const torch::Tensor& obs_n, const torch::Tensor& priv_n) const;
  PpoConfig config_;
  int obs_dim_, priv_dim_, act_dim_;
  ActorCritic model_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  double learning_rate_;
  std::mt19937_64 rng_;
  std::vector<float> demo_obs_, demo_expert_;  ///< keep_demonstrations
  double demo_weight_ = 0;
};

/// KL(old || new) of two diagonal Gaussians, summed over the last dimension (one value per row):
/// sum log(sigma_new / sigma_old) + (sigma_old^2 + (mu_old - mu_new)^2) / (2 sigma_new^2) - 1/2, as
/// rsl_rl computes it for the adaptive learning rate.
torch::Tensor gaussian_kl(const torch::Tensor& old_mean, const torch::Tensor& old_log_std, const torch::Tensor& mean,
                          const torch::Tensor& log_std);

/// Normalized inputs as a [rows, dim] tensor: clamp((x - mean) / std, -10, 10), as Policy does.
torch::Tensor normalize(const std::vector<float>& raw, int dim, const RunningNormalizer& norm);

}  // namespace scenebot::rl
