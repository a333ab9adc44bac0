#include "ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace scenebot::rl {
namespace {

torch::nn::Sequential mlp(int in, const std::vector<int>& hidden, int out) {
  torch::nn::Sequential net;
  int prev = in;
  for (int h : hidden) {
    net->push_back(torch::nn::Linear(prev, h));
    net->push_back(torch::nn::ELU());
    prev = h;
  }
  net->push_back(torch::nn::Linear(prev, out));
  return net;
}

std::vector<torch::nn::Linear> linears(const torch::nn::Sequential& net) {
  std::vector<torch::nn::Linear> out;
  for (const auto& m : net->children()) {
    if (auto l = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) out.emplace_back(l);
  }
  return out;
}

}  // namespace

ActorCriticImpl::ActorCriticImpl(int obs_dim, int priv_dim, int act_dim, const std::vector<int>& hidden,
                                 double init_noise_std) {
  actor = register_module("actor", mlp(obs_dim, hidden, act_dim));
  critic = register_module("critic", mlp(obs_dim + priv_dim, hidden, 1));
  log_std = register_parameter("log_std", torch::full({act_dim}, std::log(init_noise_std)));
}

torch::Tensor normalize(const std::vector<float>& raw, int dim, const RunningNormalizer& norm) {
  const auto rows = static_cast<std::int64_t>(raw.size()) / dim;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(raw.data()), {rows, dim}, torch::kFloat32);
  const std::vector<float> mean = norm.mean(), stddev = norm.stddev();
  const torch::Tensor m = torch::from_blob(const_cast<float*>(mean.data()), {dim}, torch::kFloat32).clone();
  const torch::Tensor s = torch::from_blob(const_cast<float*>(stddev.data()), {dim}, torch::kFloat32).clone();
  return ((x - m) / s).clamp(-control::kNormClip, control::kNormClip);
}

Ppo::Ppo(const PpoConfig& config, int obs_dim, int priv_dim, int act_dim, std::uint64_t seed)
    : config_(config),
      obs_dim_(obs_dim),
      priv_dim_(priv_dim),
      act_dim_(act_dim),
      model_(nullptr),
      learning_rate_(config.learning_rate),
      rng_(seed) {
  torch::manual_seed(seed);  // the initial weights (torch's generator is used nowhere else)
  model_ = ActorCritic(obs_dim, priv_dim, act_dim, config.hidden, config.init_noise_std);
  optimizer_ = std::make_unique<torch::optim::Adam>(model_->parameters(), torch::optim::AdamOptions(learning_rate_));
}

void Ppo::warm_start(const Ppo& source, const std::vector<std::int64_t>& obs_columns,
                     const std::vector<std::int64_t>& priv_columns) {
  const bool priv_fits =
      priv_columns.empty()
          ? source.priv_dim_ == priv_dim_
          : static_cast<int>(priv_columns.size()) == priv_dim_ &&
                std::ranges::all_of(priv_columns, [&](std::int64_t i) { return i < source.priv_dim_; });
  if (static_cast<int>(obs_columns.size()) != obs_dim_ || !priv_fits || source.act_dim_ != act_dim_ ||
      source.config_.hidden != config_.hidden) {
    throw std::invalid_argument("warm start: the source network's shape does not fit");
  }
  torch::NoGradGuard guard;
  // `src` (a source parameter or one of its Adam moments) in this network's shape: the first
  // layers' [hidden, inputs] matrices by observation column (the critic's privileged inputs one to
  // one), an input the source lacks filled from `fill` (one value per row); the rest as they are
  const auto remap = [&](const std::string& name, const torch::Tensor& src, const torch::Tensor& fill) {
    if (name != "actor.0.weight" && name != "critic.0.weight") return src.clone();
    const std::int64_t priv = name == "critic.0.weight" ? priv_dim_ : 0;
    torch::Tensor out = torch::empty({src.size(0), obs_dim_ + priv}, src.options());
    for (int j = 0; j < obs_dim_; ++j) {
      const std::int64_t i = obs_columns[static_cast<std::size_t>(j)];
      out.select(1, j).copy_(i >= 0 ? src.select(1, i) : fill);
    }
    for (std::int64_t k = 0; k < priv; ++k) {
      const std::int64_t i = priv_columns.empty() ? k : priv_columns[static_cast<std::size_t>(k)];
      out.select(1, obs_dim_ + k).copy_(i >= 0 ? src.select(1, source.obs_dim_ + i) : fill);
    }
    return out;
  };
  const auto from = source.model_->named_parameters();
  for (auto& item : model_->named_parameters()) {  // a new input's weights 0: the source's outputs
    const torch::Tensor& src = from[item.key()];
    item.value().copy_(remap(item.key(), src, torch::zeros({src.size(0)}, src.options())));
  }
  // The optimizer goes on from the source's rate and Adam state (step, moments, remapped), as a
  // resume would: a fresh Adam's first steps move every weight by the full rate (m / sqrt(v) =
  // sign(g)). A new input has no momentum and its row's mean second moment, so its weights move at
  // the pace of their neighbours'.
  learning_rate_ = source.learning_rate_;
  optimizer_ = std::make_unique<torch::optim::Adam>(model_->parameters(), torch::optim::AdamOptions(learning_rate_));
  const auto key = [](const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); };
  const auto& from_state = source.optimizer_->state();
  for (auto& item : model_->named_parameters()) {
    const auto it = from_state.find(key(from[item.key()]));
    if (it == from_state.end()) continue;  // the source never stepped
    const auto& s = static_cast<const torch::optim::AdamParamState&>(*it->second);
    auto state = std::make_unique<torch::optim::AdamParamState>();
    state->step(s.step());
    const torch::Tensor& v = s.exp_avg_sq();
    state->exp_avg(remap(item.key(), s.exp_avg(), torch::zeros({v.size(0)}, v.options())));
    state->exp_avg_sq(remap(item.key(), v, v.dim() == 2 ? v.mean(1) : torch::Tensor()));
    optimizer_->state()[key(item.value())] = std::move(state);
  }
}

torch::Tensor gaussian_kl(const torch::Tensor& old_mean, const torch::Tensor& old_log_std, const torch::Tensor& mean,
                          const torch::Tensor& log_std) {
  // per dimension: log(sigma_new / sigma_old) + (sigma_old^2 + (mu_old - mu_new)^2) / (2 sigma_new^2) - 1/2
  return (log_std - old_log_std +
          (torch::exp(2 * old_log_std) + (old_mean - mean).pow(2)) / (2 * torch::exp(2 * log_std)) - 0.5)
      .sum(-1);
}

torch::Tensor Ppo::critic_input(const torch::Tensor& obs_n, const torch::Tensor& priv_n) const {
  return torch::cat({obs_n, priv_n}, 1);
}

void Ppo::keep_demonstrations(std::vector<float> obs, std::vector<float> expert, double weight) {
  const std::size_t states = obs.size() / static_cast<std::size_t>(obs_dim_);
  if (weight < 0 || obs.size() != states * static_cast<std::size_t>(obs_dim_) ||
      expert.size() != states * static_cast<std::size_t>(act_dim_) || (weight > 0 && states == 0))
    throw std::invalid_argument("demonstrations: " + std::to_string(obs.size()) + " observation values and " +
                                std::to_string(expert.size()) + " actions do not make whole states");
  demo_obs_ = std::move(obs);
  demo_expert_ = std::move(expert);
  demo_weight_ = weight;
}

UpdateStats Ppo::update(const Batch& b, const RunningNormalizer& obs_norm, const RunningNormalizer& priv_norm,
                        bool distill) {
  const std::int64_t n = b.num_envs, steps = b.num_steps, total = n * steps;
  if (distill && b.teacher_actions.size() != static_cast<std::size_t>(total * act_dim_))
    throw std::invalid_argument("distillation: the batch has no teacher action for every sample");
  const torch::Tensor teacher =
      distill ? torch::from_blob(const_cast<float*>(b.teacher_actions.data()), {total, act_dim_}, torch::kFloat32)
              : torch::Tensor();
  const torch::Tensor obs = normalize(b.obs, obs_dim_, obs_norm);
  const torch::Tensor cin = critic_input(obs, normalize(b.priv, priv_dim_, priv_norm));
  const torch::Tensor actions =
      torch::from_blob(const_cast<float*>(b.actions.data()), {total, act_dim_}, torch::kFloat32);
  const torch::Tensor old_log_prob = torch::from_blob(const_cast<float*>(b.log_probs.data()), {total}, torch::kFloat32);
  torch::Tensor values, last_values, old_mean, advantages, returns;
  {
    torch::NoGradGuard guard;
    values = model_->critic->forward(cin).view({steps, n});
    last_values = model_->critic
                      ->forward(critic_input(normalize(b.last_obs, obs_dim_, obs_norm),
                                             normalize(b.last_priv, priv_dim_, priv_norm)))
                      .view({n});
    old_mean = model_->actor->forward(obs);
    // GAE; a clip end is a time-out: its value is bootstrapped into the reward
    const torch::Tensor rewards = torch::from_blob(const_cast<float*>(b.rewards.data()), {steps, n}, torch::kFloat32) *
                                  static_cast<float>(config_.reward_scale);
    std::vector<float> done_f(b.dones.size()), timeout_f(b.dones.size());
    for (std::size_t i = 0; i < b.dones.size(); ++i) {
      done_f[i] = b.dones[i] != 0;
      timeout_f[i] = b.dones[i] == 2;
    }
    const torch::Tensor done = torch::from_blob(done_f.data(), {steps, n}, torch::kFloat32);
    const torch::Tensor timeout = torch::from_blob(timeout_f.data(), {steps, n}, torch::kFloat32);
    const torch::Tensor r = rewards + static_cast<float>(config_.gamma) * values * timeout;
    advantages = torch::zeros({steps, n});
    torch::Tensor next_adv = torch::zeros({n}), next_value = last_values;
    for (std::int64_t t = steps - 1; t >= 0; --t) {
      const torch::Tensor not_done = 1.0f - done[t];
      const torch::Tensor delta = r[t] + static_cast<float>(config_.gamma) * next_value * not_done - values[t];
      next_adv = delta + static_cast<float>(config_.gamma * config_.lambda) * not_done * next_adv;
      advantages[t] = next_adv;
      next_value = values[t];
    }
    returns = (advantages + values).view({total});
    advantages = advantages.view({total});
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8f);
    values = values.view({total});
  }
  const bool demos = demo_weight_ > 0 && !distill;
  const std::int64_t demo_states = static_cast<std::int64_t>(demo_expert_.size()) / act_dim_;
  const torch::Tensor demo_obs = demos ? normalize(demo_obs_, obs_dim_, obs_norm) : torch::Tensor();
  const torch::Tensor demo_expert =
      demos ? torch::from_blob(demo_expert_.data(), {demo_states, act_dim_}, torch::kFloat32) : torch::Tensor();
  std::uniform_int_distribution<std::int64_t> demo_state(0, std::max<std::int64_t>(0, demo_states - 1));
  UpdateStats stats;
  const torch::Tensor old_log_std = model_->log_std.detach().clone();
  const std::int64_t mb = std::max<std::int64_t>(1, total / config_.minibatches);
  std::vector<std::int64_t> order(static_cast<std::size_t>(total));
  int updates = 0;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng_);
    for (int m = 0; m < config_.minibatches; ++m) {
      const std::int64_t begin = m * mb, end = m + 1 == config_.minibatches ? total : begin + mb;
      const torch::Tensor idx = torch::from_blob(order.data() + begin, {end - begin}, torch::kInt64);
      const torch::Tensor o = obs.index_select(0, idx), a = actions.index_select(0, idx);
      const torch::Tensor mean = model_->actor->forward(o);
      const torch::Tensor log_std = model_->log_std;
      const torch::Tensor var = torch::exp(2 * log_std);
      const torch::Tensor log_prob = (-(a - mean).pow(2) / (2 * var) - log_std - 0.5 * std::log(2 * M_PI)).sum(1);
      const torch::Tensor entropy = (0.5 + 0.5 * std::log(2 * M_PI) + log_std).sum();
      // adaptive learning rate from the KL between the batch's policy and the current one (not
      // while distilling: the student is meant to move as far as its teacher is)
      if (config_.desired_kl > 0 && !distill) {
        torch::NoGradGuard guard;
        const torch::Tensor om = old_mean.index_select(0, idx);
        const double k = gaussian_kl(om, old_log_std, mean, log_std).mean().item<double>();
        stats.kl += k;
        if (k > 2.0 * config_.desired_kl)
          learning_rate_ = std::max(1e-5, learning_rate_ / 1.5);
        else if (k < 0.5 * config_.desired_kl && k > 0)
          learning_rate_ = std::min(1e-2, learning_rate_ * 1.5);
        for (auto& group : optimizer_->param_groups())
          static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate_);
      }
      torch::Tensor surrogate;
      if (distill) {  // behaviour cloning on the student's own states
        surrogate = (mean - teacher.index_select(0, idx)).pow(2).sum(1).mean();
      } else {
        const torch::Tensor ratio = torch::exp(log_prob - old_log_prob.index_select(0, idx));
        const torch::Tensor adv = advantages.index_select(0, idx);
        surrogate = -torch::min(ratio * adv, ratio.clamp(1 - config_.clip, 1 + config_.clip) * adv).mean();
      }
      torch::Tensor imitation = torch::zeros({});
      if (demos) {  // DAPG: the demonstrations' actions stay a target beside the surrogate
        std::vector<std::int64_t> rows(static_cast<std::size_t>(end - begin));
        for (std::int64_t& r : rows) r = demo_state(rng_);
        const torch::Tensor di = torch::from_blob(rows.data(), {end - begin}, torch::kInt64);
        imitation = (model_->actor->forward(demo_obs.index_select(0, di)) - demo_expert.index_select(0, di))
                        .pow(2)
                        .sum(1)
                        .mean();
      }
      const torch::Tensor v = model_->critic->forward(cin.index_select(0, idx)).view({-1});
      const torch::Tensor v_old = values.index_select(0, idx), ret = returns.index_select(0, idx);
      const torch::Tensor v_clipped = v_old + (v - v_old).clamp(-config_.clip, config_.clip);
      const torch::Tensor value_loss = torch::max((v - ret).pow(2), (v_clipped - ret).pow(2)).mean();
      const torch::Tensor loss = surrogate + config_.value_coef * value_loss -
                                 (distill ? 0.0 : config_.entropy) * entropy + demo_weight_ * imitation;
      optimizer_->zero_grad();
      loss.backward();
      torch::nn::utils::clip_grad_norm_(model_->parameters(), config_.max_grad_norm);
      optimizer_->step();
      stats.value_loss += value_loss.item<double>();
      stats.surrogate += surrogate.item<double>();
      stats.entropy += entropy.item<double>();
      stats.demonstration_error += imitation.item<double>();
      ++updates;
    }
  }
  stats.value_loss /= updates;
  stats.surrogate /= updates;
  stats.entropy /= updates;
  stats.kl /= updates;
  stats.demonstration_error /= updates;
  stats.learning_rate = learning_rate_;
  stats.noise_std = torch::exp(model_->log_std).mean().item<double>();
  return stats;
}

control::Policy Ppo::export_policy(const RunningNormalizer& obs_norm, const control::Ablation& ablation,
                                   control::ActionRule action_rule, int layout_version) const {
  std::vector<control::Mlp::Layer> layers;
  for (const auto& l : linears(model_->actor)) {
    const torch::Tensor w = l->weight.detach().contiguous(), bias = l->bias.detach().contiguous();
    control::Mlp::Layer layer;
    layer.weight = Eigen::Map<const control::Mlp::Matrix>(w.data_ptr<float>(), w.size(0), w.size(1));
    layer.bias = Eigen::Map<const Eigen::VectorXf>(bias.data_ptr<float>(), bias.size(0));
    layers.push_back(std::move(layer));
  }
  const torch::Tensor ls = model_->log_std.detach().contiguous();
  return control::Policy(ablation, obs_norm.mean(), obs_norm.stddev(), control::Mlp(std::move(layers)),
                         std::vector<float>(ls.data_ptr<float>(), ls.data_ptr<float>() + ls.numel()), action_rule,
                         layout_version);
}

void Ppo::import_actor(const control::Policy& policy) {
  const auto layers = linears(model_->actor);
  const auto& from = policy.actor().layers();
  if (from.size() != layers.size()) {
    throw std::invalid_argument("the policy's actor has " + std::to_string(from.size()) + " layers, this one " +
                                std::to_string(layers.size()));
  }
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const auto& w = from[i].weight;
    if (w.rows() != layers[i]->weight.size(0) || w.cols() != layers[i]->weight.size(1)) {
      throw std::invalid_argument("the policy's actor layer " + std::to_string(i) + " is " + std::to_string(w.rows()) +
                                  " x " + std::to_string(w.cols()) + ", this one " +
                                  std::to_string(layers[i]->weight.size(0)) + " x " +
                                  std::to_string(layers[i]->weight.size(1)));
    }
    // both row-major [out, in]
    layers[i]->weight.copy_(torch::from_blob(const_cast<float*>(w.data()), {w.rows(), w.cols()}, torch::kFloat32));
    layers[i]->bias.copy_(
        torch::from_blob(const_cast<float*>(from[i].bias.data()), {from[i].bias.size()}, torch::kFloat32));
  }
  const auto& log_std = policy.log_std();
  if (static_cast<std::int64_t>(log_std.size()) != model_->log_std.numel())
    throw std::invalid_argument("the policy acts on " + std::to_string(log_std.size()) + " joints");
  model_->log_std.copy_(torch::from_blob(const_cast<float*>(log_std.data()),
                                         {static_cast<std::int64_t>(log_std.size())}, torch::kFloat32));
}

bool Ppo::finite() const {
  for (const auto& p : model_->parameters()) {
    if (!torch::isfinite(p).all().item<bool>()) return false;
  }
  return true;
}

void Ppo::save(torch::serialize::OutputArchive& archive) const {
  torch::serialize::OutputArchive model, optimizer;
  model_->save(model);
  optimizer_->save(optimizer);
  archive.write("model", model);
  archive.write("optimizer", optimizer);
  archive.write("learning_rate", c10::IValue(learning_rate_));
  std::ostringstream rng;
  rng << rng_;
  archive.write("minibatch_rng", c10::IValue(rng.str()));
}

void Ppo::load(torch::serialize::InputArchive& archive) {
  torch::serialize::InputArchive model, optimizer;
  archive.read("model", model);
  archive.read("optimizer", optimizer);
  model_->load(model);
  optimizer_->load(optimizer);
  c10::IValue lr, rng;
  archive.read("learning_rate", lr);
  archive.read("minibatch_rng", rng);
  learning_rate_ = lr.toDouble();
  for (auto& group : optimizer_->param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate_);
  std::istringstream in(rng.toStringRef());
  in >> rng_;
}

}  // namespace scenebot::rl
