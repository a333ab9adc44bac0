// PPO internals on libtorch: the exported policy (Eigen, no libtorch) gives libtorch's actions
// within 1e-5; GAE on a hand-checked case; an update moves the policy and stays finite.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "ppo.hpp"

namespace rl = scenebot::rl;
namespace sc = scenebot::control;

namespace {

rl::Batch synthetic_batch(int envs, int steps, int obs, int priv, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  rl::Batch b;
  b.num_envs = envs;
  b.num_steps = steps;
  b.obs_dim = obs;
  b.priv_dim = priv;
  b.act_dim = 29;
  const std::size_t total = b.samples();
  for (std::size_t i = 0; i < total * static_cast<std::size_t>(obs); ++i) b.obs.push_back(3.0f * n(rng) + 1.0f);
  for (std::size_t i = 0; i < total * static_cast<std::size_t>(priv); ++i) b.priv.push_back(n(rng));
  for (std::size_t i = 0; i < total * 29; ++i) b.actions.push_back(0.5f * n(rng));
  for (std::size_t i = 0; i < total; ++i) {
    b.log_probs.push_back(-20.0f + n(rng));
    b.rewards.push_back(b.actions[i * 29] > 0 ? 1.0f : 0.0f);  // reward the first joint's positive actions
    b.dones.push_back(i % 7 == 0 ? 1 : 0);
  }
  b.last_obs.assign(static_cast<std::size_t>(envs * obs), 0.5f);
  b.last_priv.assign(static_cast<std::size_t>(envs * priv), 0.0f);
  return b;
}

// The small learner of the distillation tests: 12 observations, 3 privileged, [64, 64].
constexpr int kObs = 12, kPriv = 3;
rl::PpoConfig small_config() {
  rl::PpoConfig config;
  config.hidden = {64, 64};
  config.learning_rate = 3e-3;
  return config;
}

// A teacher whose actions are a linear function of the observation: a = 0.3 W (x - 1) / 3, about
// unit scale on synthetic_batch's observations.
struct LinearTeacher {
  Eigen::MatrixXf w{29, kObs};
  explicit LinearTeacher(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (int i = 0; i < w.size(); ++i) w.data()[i] = 0.3f * n(rng);
  }
  std::vector<float> label(const std::vector<float>& obs) const {
    const std::size_t rows = obs.size() / kObs;
    std::vector<float> a(rows * 29);
    for (std::size_t i = 0; i < rows; ++i) {
      Eigen::Map<const Eigen::VectorXf> x(obs.data() + i * kObs, kObs);
      Eigen::Map<Eigen::VectorXf>(a.data() + i * 29, 29) = w * ((x.array() - 1.0f) / 3.0f).matrix();
    }
    return a;
  }
};

// Mean over the states of |policy mean - target|^2, through the exported policy.
double squared_error(const rl::Ppo& ppo, const sc::RunningNormalizer& obs_norm, const std::vector<float>& obs,
                     const std::vector<float>& target) {
  const sc::Policy p = ppo.export_policy(obs_norm, sc::Ablation{});
  const std::size_t rows = obs.size() / kObs;
  double e = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    std::vector<float> a(29);
    p.act(std::span<const float>(obs.data() + i * kObs, kObs), a);
    for (std::size_t j = 0; j < 29; ++j) e += std::pow(a[j] - target[i * 29 + j], 2);
  }
  return e / static_cast<double>(rows);
}

}  // namespace

TEST(Ppo, EigenPolicyMatchesLibtorchWithin1e5) {
  torch::set_num_threads(1);
  const int obs = static_cast<int>(sc::Layout(sc::Ablation{}).dim()), priv = 54;
  rl::PpoConfig config;  // the real network: [512, 256, 128]
  rl::Ppo ppo(config, obs, priv, 29, 11);
  // a trained-looking state: a non-trivial normalizer and a few updates
  sc::RunningNormalizer obs_norm(static_cast<std::size_t>(obs)), priv_norm(static_cast<std::size_t>(priv));
  const rl::Batch b = synthetic_batch(8, 6, obs, priv, 1);
  obs_norm.update(b.obs, b.samples());
  priv_norm.update(b.priv, b.samples());
  for (int i = 0; i < 3; ++i) ppo.update(b, obs_norm, priv_norm);
  const sc::Policy exported = ppo.export_policy(obs_norm, sc::Ablation{});
  // through the file, as the deployment reads it
  const sc::Policy policy =
      sc::Policy::from_safetensors(sc::SafeTensors::parse(exported.to_safetensors().serialize(), "memory"), "memory");

  const int rows = 64;
  std::mt19937_64 rng(2);
  std::normal_distribution<float> n(0.0f, 4.0f);
  std::vector<float> raw(static_cast<std::size_t>(rows * obs));
  for (auto& v : raw) v = n(rng);  // some beyond the normalizer's clip
  torch::NoGradGuard guard;
  const torch::Tensor expected = ppo.model()->actor->forward(rl::normalize(raw, obs, obs_norm)).contiguous();
  double worst = 0;
  for (int r = 0; r < rows; ++r) {
    std::vector<float> act(29);
    policy.act(std::span<const float>(raw.data() + r * obs, static_cast<std::size_t>(obs)), act);
    for (int j = 0; j < 29; ++j)
      worst = std::max(worst,
                       static_cast<double>(std::abs(act[static_cast<std::size_t>(j)] - expected[r][j].item<float>())));
  }
  EXPECT_LT(worst, 1e-5) << "largest action difference over " << rows << " x 29";
  const torch::Tensor log_std = ppo.model()->log_std.contiguous();
  for (int j = 0; j < 29; ++j) EXPECT_EQ(policy.log_std()[static_cast<std::size_t>(j)], log_std[j].item<float>());
  std::printf("largest Eigen - libtorch action difference: %.3g\n", worst);
}

// Ppo::import_actor (`init_actor_from`): a trained learner's exported actor copied into another of
// other weights exports the same actor and action noise exactly, and its critic is untouched; an
// actor of other hidden layers is refused naming the layer.
TEST(Ppo, AnImportedActorIsTheExportedOne) {
  sc::RunningNormalizer obs_norm(kObs), priv_norm(kPriv);
  const rl::Batch b = synthetic_batch(8, 6, kObs, kPriv, 1);
  obs_norm.update(b.obs, b.samples());
  priv_norm.update(b.priv, b.samples());
  rl::Ppo trained(small_config(), kObs, kPriv, 29, 7), other(small_config(), kObs, kPriv, 29, 8);
  for (int i = 0; i < 3; ++i) trained.update(b, obs_norm, priv_norm);
  const sc::Policy exported = trained.export_policy(obs_norm, sc::Ablation{});
  const torch::Tensor critic_before = other.model()->critic->forward(torch::ones({1, kObs + kPriv})).detach().clone();
  other.import_actor(exported);
  const sc::Policy again = other.export_policy(obs_norm, sc::Ablation{});
  ASSERT_EQ(again.actor().layers().size(), exported.actor().layers().size());
  for (std::size_t i = 0; i < again.actor().layers().size(); ++i) {
    EXPECT_EQ(again.actor().layers()[i].weight, exported.actor().layers()[i].weight) << "layer " << i;
    EXPECT_EQ(again.actor().layers()[i].bias, exported.actor().layers()[i].bias) << "layer " << i;
  }
  EXPECT_EQ(again.log_std(), exported.log_std());
  EXPECT_TRUE(torch::equal(other.model()->critic->forward(torch::ones({1, kObs + kPriv})), critic_before));
  rl::PpoConfig wider = small_config();
  wider.hidden = {64, 32};
  rl::Ppo narrow(wider, kObs, kPriv, 29, 9);
  try {
    narrow.import_actor(exported);
    ADD_FAILURE() << "a [64, 64] actor went into a [64, 32] one";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1 is 64 x 64, this one 32 x 64"), std::string::npos) << e.what();
  }
}

TEST(Ppo, UpdateLearnsTheSyntheticPreferenceAndStaysFinite) {
  torch::set_num_threads(1);
  rl::PpoConfig config;
  config.hidden = {32, 32};
  config.desired_kl = 0;  // a fixed rate: the test watches the mean move
  config.learning_rate = 3e-3;
  const int obs = 12, priv = 3;
  rl::Ppo ppo(config, obs, priv, 29, 5);
  sc::RunningNormalizer obs_norm(obs), priv_norm(priv);
  rl::Batch b = synthetic_batch(16, 24, obs, priv, 3);
  // log-probs of the batch under the current policy, as a worker would report them
  const sc::Policy p0 = ppo.export_policy(obs_norm, sc::Ablation{});
  const auto mean_first = [&](const sc::Policy& p) {
    double m = 0;
    for (std::size_t i = 0; i < b.samples(); ++i) {
      Eigen::Map<const Eigen::VectorXf> x(b.obs.data() + i * obs, obs);
      m += p.actor().forward(p.normalize(x))(0, 0);
    }
    return m / static_cast<double>(b.samples());
  };
  for (std::size_t i = 0; i < b.samples(); ++i) {
    Eigen::Map<const Eigen::VectorXf> x(b.obs.data() + i * obs, obs);
    const Eigen::VectorXf mu = p0.actor().forward(p0.normalize(x));
    b.log_probs[i] = sc::gaussian_log_prob(std::span<const float>(b.actions.data() + i * 29, 29),
                                           std::span<const float>(mu.data(), 29), p0.log_std());
  }
  const double before = mean_first(p0);
  rl::UpdateStats s;
  for (int i = 0; i < 5; ++i) s = ppo.update(b, obs_norm, priv_norm);
  EXPECT_TRUE(ppo.finite());
  EXPECT_TRUE(std::isfinite(s.value_loss) && std::isfinite(s.surrogate) && std::isfinite(s.kl));
  const double after = mean_first(ppo.export_policy(obs_norm, sc::Ablation{}));
  EXPECT_GT(after, before + 0.05) << "joint 0's mean action should move toward the rewarded sign";
}

// Distillation (DAgger's update): with the batch's teacher actions a linear function of the
// observation, the actor's squared error to them falls to a small share of where it began, on
// observations it was not fitted on too; the noise is left as it was.
TEST(Ppo, DistillingFitsTheTeachersActions) {
  torch::set_num_threads(1);
  rl::Ppo ppo(small_config(), kObs, kPriv, 29, 7);
  sc::RunningNormalizer obs_norm(kObs), priv_norm(kPriv);
  const LinearTeacher teacher(9);
  rl::Batch held_out = synthetic_batch(16, 24, kObs, kPriv, 100);
  held_out.teacher_actions = teacher.label(held_out.obs);
  obs_norm.update(held_out.obs, held_out.samples());
  const double before = squared_error(ppo, obs_norm, held_out.obs, held_out.teacher_actions);
  const float noise_before = ppo.model()->log_std[0].item<float>();
  rl::UpdateStats s;
  for (int k = 0; k < 40; ++k) {
    rl::Batch b = synthetic_batch(16, 24, kObs, kPriv, static_cast<std::uint64_t>(k));
    b.teacher_actions = teacher.label(b.obs);
    s = ppo.update(b, obs_norm, priv_norm, true);
  }
  const double after = squared_error(ppo, obs_norm, held_out.obs, held_out.teacher_actions);
  std::printf("squared error to the teacher: %.3f -> %.4f (held-out samples); last batch's loss %.4f\n", before, after,
              s.surrogate);
  EXPECT_GT(before, 1.0);
  EXPECT_LT(after, 0.05 * before);
  EXPECT_NEAR(s.surrogate, after, 0.5 * after + 0.01);  // the loss it reports is that error
  EXPECT_EQ(ppo.model()->log_std[0].item<float>(), noise_before);
  rl::Batch unlabelled = synthetic_batch(4, 4, kObs, kPriv, 1);
  EXPECT_THROW(ppo.update(unlabelled, obs_norm, priv_norm, true), std::invalid_argument);
}

// Demonstrations kept in every update (DAPG): two learners from the same weights take the same PPO
// updates; the one that keeps an expert's demonstrations (actions a linear function of the state)
// ends near the expert's actions on those states, the other does not, and the error it reports is
// the one measured through the exported policy.
TEST(Ppo, KeptDemonstrationsHoldTheActorToTheExpertBesidePpo) {
  torch::set_num_threads(1);
  rl::Ppo plain(small_config(), kObs, kPriv, 29, 7), keeping(small_config(), kObs, kPriv, 29, 7);
  sc::RunningNormalizer obs_norm(kObs), priv_norm(kPriv);
  const rl::Batch demos = synthetic_batch(8, 16, kObs, kPriv, 50);
  const std::vector<float> expert = LinearTeacher(9).label(demos.obs);
  obs_norm.update(demos.obs, demos.samples());
  const double before = squared_error(plain, obs_norm, demos.obs, expert);
  EXPECT_THROW(keeping.keep_demonstrations(std::vector<float>(kObs + 1), std::vector<float>(29), 1.0),
               std::invalid_argument);
  keeping.keep_demonstrations(demos.obs, expert, 1.0);
  rl::UpdateStats s_plain, s_keeping;
  for (int k = 0; k < 40; ++k) {
    const rl::Batch b = synthetic_batch(16, 24, kObs, kPriv, static_cast<std::uint64_t>(k));
    s_plain = plain.update(b, obs_norm, priv_norm);
    s_keeping = keeping.update(b, obs_norm, priv_norm);
  }
  const double after_plain = squared_error(plain, obs_norm, demos.obs, expert);
  const double after_keeping = squared_error(keeping, obs_norm, demos.obs, expert);
  std::printf("squared error to the demonstrations: %.3f -> PPO alone %.3f, PPO keeping them %.4f (reported %.4f)\n",
              before, after_plain, after_keeping, s_keeping.demonstration_error);
  EXPECT_GT(before, 1.0);
  EXPECT_GT(after_plain, 0.5 * before);
  EXPECT_LT(after_keeping, 0.1 * before);
  EXPECT_EQ(s_plain.demonstration_error, 0.0);
  EXPECT_NEAR(s_keeping.demonstration_error, after_keeping, 0.5 * after_keeping + 0.02);
  EXPECT_TRUE(keeping.finite());
}

// A warm start copies the source's networks column by column: into the same layout the actor
// and critic are the source's; into the Local layout (no root state) they are the source's on
// inputs whose root state is zero, for actor and critic alike.
TEST(Ppo, WarmStartMapsTheObservationColumnsBySegment) {
  torch::set_num_threads(1);
  const sc::Ablation full{}, local{.local = true};
  const sc::Layout from(full), to(local);
  const int obs = static_cast<int>(from.dim()), obs_local = static_cast<int>(to.dim()), priv = 54;
  rl::PpoConfig config;
  config.hidden = {64, 32};
  rl::Ppo source(config, obs, priv, 29, 11);
  const rl::Batch b = synthetic_batch(8, 6, obs, priv, 1);
  sc::RunningNormalizer obs_norm(static_cast<std::size_t>(obs)), priv_norm(static_cast<std::size_t>(priv));
  obs_norm.update(b.obs, b.samples());
  priv_norm.update(b.priv, b.samples());
  source.update(b, obs_norm, priv_norm);  // weights unlike any fresh network's

  std::vector<std::int64_t> same(static_cast<std::size_t>(obs)), columns(static_cast<std::size_t>(obs_local), -1);
  std::iota(same.begin(), same.end(), 0);
  for (const auto& seg : sc::kSegments) {
    if (!to.has(seg.segment)) continue;
    for (std::size_t k = 0; k < seg.size; ++k)
      columns[to.offset(seg.segment) + k] = static_cast<std::int64_t>(from.offset(seg.segment) + k);
  }
  rl::Ppo copy(config, obs, priv, 29, 5), small(config, obs_local, priv, 29, 5);
  copy.warm_start(source, same);
  small.warm_start(source, columns);
  EXPECT_THROW(small.warm_start(source, same), std::invalid_argument);

  torch::NoGradGuard guard;
  const torch::Tensor x = torch::randn({16, obs});
  torch::Tensor x0 = x.clone();
  x0.narrow(1, static_cast<std::int64_t>(from.offset(sc::Segment::kRootState)), 12).zero_();
  std::vector<torch::Tensor> kept;
  for (const auto& seg : sc::kSegments) {
    if (to.has(seg.segment))
      kept.push_back(
          x0.narrow(1, static_cast<std::int64_t>(from.offset(seg.segment)), static_cast<std::int64_t>(seg.size)));
  }
  const torch::Tensor xl = torch::cat(kept, 1);
  const torch::Tensor p = torch::randn({16, priv});
  const double same_actor =
      (copy.model()->actor->forward(x) - source.model()->actor->forward(x)).abs().max().item<double>();
  const double local_actor =
      (small.model()->actor->forward(xl) - source.model()->actor->forward(x0)).abs().max().item<double>();
  const double local_critic =
      (small.model()->critic->forward(torch::cat({xl, p}, 1)) - source.model()->critic->forward(torch::cat({x0, p}, 1)))
          .abs()
          .max()
          .item<double>();
  const double moved =
      (small.model()->actor->forward(xl) - source.model()->actor->forward(x)).abs().max().item<double>();
  std::printf("largest action difference: same layout %.2e, local %.2e (critic %.2e); with the root state %.3f\n",
              same_actor, local_actor, local_critic, moved);
  EXPECT_LT(same_actor, 1e-6);
  EXPECT_LT(local_actor, 1e-5);
  EXPECT_LT(local_critic, 1e-5);
  EXPECT_GT(moved, 1e-3);  // the root state mattered to the source: the comparison can fail
  EXPECT_TRUE(torch::equal(copy.model()->log_std, source.model()->log_std));
}

// A warm start goes on with the source's optimizer (rate and Adam moments): into the same layout
// the next update is the source's own, to float rounding. A fresh Adam would move every weight by
// the full rate at its first step (m / sqrt(v) = sign(g)).
TEST(Ppo, WarmStartGoesOnWithTheSourcesOptimizer) {
  torch::set_num_threads(1);
  const int obs = 40, priv = 54;
  rl::PpoConfig config;
  config.hidden = {64, 32};
  config.minibatches = 1;  // the update is then independent of the minibatch order
  config.epochs = 1;
  rl::Ppo source(config, obs, priv, 29, 11);
  sc::RunningNormalizer obs_norm(static_cast<std::size_t>(obs)), priv_norm(static_cast<std::size_t>(priv));
  for (std::uint64_t k = 1; k <= 3; ++k) {  // Adam moments and an adapted rate
    const rl::Batch b = synthetic_batch(8, 6, obs, priv, k);
    obs_norm.update(b.obs, b.samples());
    priv_norm.update(b.priv, b.samples());
    source.update(b, obs_norm, priv_norm);
  }
  std::vector<std::int64_t> same(static_cast<std::size_t>(obs));
  std::iota(same.begin(), same.end(), 0);
  rl::PpoConfig other = config;
  other.learning_rate = config.learning_rate / 7;  // the rate its config starts from is not the source's
  rl::Ppo resumed(other, obs, priv, 29, 5);
  resumed.warm_start(source, same);
  EXPECT_EQ(resumed.learning_rate(), source.learning_rate());
  const rl::Batch next = synthetic_batch(8, 6, obs, priv, 9);
  const auto actor_weights = [](rl::Ppo& p) { return p.model()->actor->named_parameters()["0.weight"].clone(); };
  const torch::Tensor before = actor_weights(source);
  source.update(next, obs_norm, priv_norm);
  resumed.update(next, obs_norm, priv_norm);
  const double step = (actor_weights(source) - before).abs().max().item<double>();
  const double off = (actor_weights(resumed) - actor_weights(source)).abs().max().item<double>();
  std::printf("first-layer step %.2e; the warm-started network's off by %.2e\n", step, off);
  EXPECT_GT(step, 1e-6);
  EXPECT_LT(off, 1e-3 * step);  // a fresh Adam's step would be sign(g) * rate: as large as the step itself
}

// A run resumed across a layout bump (2 -> 3: the arms' references added) carries its networks
// over by segment with zero weights on the new inputs: actor and critic compute the source's on
// any input, whatever the arms' references are, until learning moves those weights.
TEST(Ppo, WarmStartAcrossALayoutBumpComputesTheSourcesNetworks) {
  torch::set_num_threads(1);
  const sc::Layout from(sc::Ablation{}, 2), to(sc::Ablation{}, 3);
  ASSERT_EQ(from.dim() + 28, to.dim());
  const int obs2 = static_cast<int>(from.dim()), obs3 = static_cast<int>(to.dim()), priv = 54;
  rl::PpoConfig config;
  config.hidden = {64, 32};
  rl::Ppo source(config, obs2, priv, 29, 11);
  std::vector<std::int64_t> columns(static_cast<std::size_t>(obs3), -1);
  for (const auto& seg : sc::kSegments) {
    if (!from.has(seg.segment)) continue;
    for (std::size_t k = 0; k < seg.size; ++k)
      columns[to.offset(seg.segment) + k] = static_cast<std::int64_t>(from.offset(seg.segment) + k);
  }
  rl::Ppo upgraded(config, obs3, priv, 29, 5);
  upgraded.warm_start(source, columns);

  torch::NoGradGuard guard;
  const torch::Tensor x3 = torch::randn({16, obs3}) * 3;  // arm references far from zero
  std::vector<torch::Tensor> kept;
  for (const auto& seg : sc::kSegments) {
    if (from.has(seg.segment))
      kept.push_back(
          x3.narrow(1, static_cast<std::int64_t>(to.offset(seg.segment)), static_cast<std::int64_t>(seg.size)));
  }
  const torch::Tensor x2 = torch::cat(kept, 1), p = torch::randn({16, priv});
  const double actor =
      (upgraded.model()->actor->forward(x3) - source.model()->actor->forward(x2)).abs().max().item<double>();
  const double critic = (upgraded.model()->critic->forward(torch::cat({x3, p}, 1)) -
                         source.model()->critic->forward(torch::cat({x2, p}, 1)))
                            .abs()
                            .max()
                            .item<double>();
  const double arms = upgraded.model()->actor->forward(x3).abs().max().item<double>();
  std::printf("largest difference to the layout-2 source: actor %.2e, critic %.2e (actions up to %.2f)\n", actor,
              critic, arms);
  EXPECT_LT(actor, 1e-5);
  EXPECT_LT(critic, 1e-5);
  EXPECT_GT(arms, 1e-2);  // the networks compute something: the comparison can fail
}

// A checkpoint of the 54 privileged inputs resumed with the object block appended (64): the critic
// computes the source's value whatever the new inputs hold, and the actor is untouched; a map to
// inputs the source lacks is refused.
TEST(Ppo, WarmStartIntoALongerPrivilegedBlockComputesTheSourcesCritic) {
  torch::set_num_threads(1);
  const int obs = 40, priv54 = 54, priv64 = 64;
  rl::PpoConfig config;
  config.hidden = {64, 32};
  rl::Ppo source(config, obs, priv54, 29, 11);
  std::vector<std::int64_t> same(static_cast<std::size_t>(obs)), priv_map(static_cast<std::size_t>(priv64), -1);
  std::iota(same.begin(), same.end(), 0);
  std::iota(priv_map.begin(), priv_map.begin() + priv54, 0);
  rl::Ppo longer(config, obs, priv64, 29, 5);
  longer.warm_start(source, same, priv_map);
  torch::NoGradGuard guard;
  const torch::Tensor x = torch::randn({16, obs}), p = torch::randn({16, priv54}), extra = torch::randn({16, 10}) * 3;
  const torch::Tensor v_source = source.model()->critic->forward(torch::cat({x, p}, 1));
  const double critic =
      (longer.model()->critic->forward(torch::cat({x, p, extra}, 1)) - v_source).abs().max().item<double>();
  const double actor =
      (longer.model()->actor->forward(x) - source.model()->actor->forward(x)).abs().max().item<double>();
  std::printf("critic off by %.2e (values up to %.2f), actor by %.2e\n", critic, v_source.abs().max().item<double>(),
              actor);
  EXPECT_LT(critic, 1e-5);
  EXPECT_LT(actor, 1e-6);
  EXPECT_GT(v_source.abs().max().item<double>(), 1e-3);  // the critic computes something: the comparison can fail
  std::vector<std::int64_t> beyond = priv_map;
  beyond.back() = priv54;  // a column the source does not have
  EXPECT_THROW(longer.warm_start(source, same, beyond), std::invalid_argument);
  EXPECT_THROW(longer.warm_start(source, same), std::invalid_argument);  // one to one needs the same count
}

// The adaptive learning rate's KL(old || new) against the closed form of two diagonal Gaussians:
// sigma 1 -> 0.9 alone is log 0.9 + 1 / (2 * 0.81) - 1/2 = 0.011923 per dimension (the reversed
// log term gave 0.2226 and cut the rate whenever the noise shrank); a mean shift of 0.3 at equal
// sigma 0.5 is 0.3^2 / (2 * 0.25) = 0.18.
TEST(Ppo, GaussianKlMatchesTheClosedForm) {
  using scenebot::rl::gaussian_kl;
  const torch::Tensor zero = torch::zeros({1, 4});
  const double shrink = gaussian_kl(zero, torch::zeros({4}), zero, torch::full({4}, std::log(0.9))).item<double>();
  EXPECT_NEAR(shrink, 4 * (std::log(0.9) + 1.0 / (2 * 0.81) - 0.5), 1e-6);
  EXPECT_NEAR(shrink / 4, 0.011923, 1e-5);
  const torch::Tensor log_half = torch::full({3}, std::log(0.5));
  const double shift = gaussian_kl(zero.narrow(1, 0, 3), log_half, torch::full({1, 3}, 0.3), log_half).item<double>();
  EXPECT_NEAR(shift, 3 * 0.18, 1e-6);
  // both at once, and the KL of a distribution with itself is 0
  const double both =
      gaussian_kl(torch::zeros({1, 1}), torch::zeros({1}), torch::full({1, 1}, 0.2), torch::full({1}, std::log(0.9)))
          .item<double>();
  EXPECT_NEAR(both, std::log(0.9) + (1.0 + 0.04) / (2 * 0.81) - 0.5, 1e-6);
  EXPECT_NEAR(gaussian_kl(torch::full({2, 5}, 0.7), log_half.narrow(0, 0, 1).expand({5}), torch::full({2, 5}, 0.7),
                          log_half.narrow(0, 0, 1).expand({5}))
                  .abs()
                  .max()
                  .item<double>(),
              0.0, 1e-7);
}
