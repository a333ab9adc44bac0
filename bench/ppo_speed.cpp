// Trainer speed (issue #6): PPO update samples/s (epochs x minibatches over one batch: GAE, the
// clipped losses, the adaptive learning rate) beside a bare libtorch forward + backward + Adam step
// of the same actor and critic over the same minibatches, in the same run (goal: ratio >= 0.8);
// and rollout steps/s of the Eigen-policy rollout engine on 1 and 2 threads.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <random>

#include "ppo.hpp"
#include "scenebot/core/data.hpp"
#include "scenebot/rl/rollout.hpp"
#include "report.hpp"

namespace {

namespace rl = scenebot::rl;
namespace sc = scenebot::control;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

rl::Batch random_batch(int envs, int steps, int obs, int priv) {
  std::mt19937_64 rng(1);
  std::normal_distribution<float> n;
  rl::Batch b;
  b.num_envs = envs;
  b.num_steps = steps;
  b.obs_dim = obs;
  b.priv_dim = priv;
  b.act_dim = 29;
  const std::size_t total = b.samples();
  b.obs.resize(total * static_cast<std::size_t>(obs));
  b.priv.resize(total * static_cast<std::size_t>(priv));
  b.actions.resize(total * 29);
  for (auto* v : {&b.obs, &b.priv, &b.actions}) {
    for (auto& x : *v) x = n(rng);
  }
  b.log_probs.assign(total, -30.0f);
  b.rewards.assign(total, 1.0f);
  b.dones.assign(total, 0);
  b.last_obs.assign(static_cast<std::size_t>(envs * obs), 0.0f);
  b.last_priv.assign(static_cast<std::size_t>(envs * priv), 0.0f);
  return b;
}

/// The same networks and minibatches, with nothing but a forward pass, a loss, backward and Adam.
double bare_samples_per_s(const rl::PpoConfig& c, int obs, int priv, std::int64_t total, int repeats) {
  rl::ActorCritic net(obs, priv, 29, c.hidden, c.init_noise_std);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-4));
  const std::int64_t mb = total / c.minibatches;
  const torch::Tensor x = torch::randn({mb, obs}), xc = torch::randn({mb, obs + priv}), a = torch::randn({mb, 29});
  const auto t0 = Clock::now();
  for (int r = 0; r < repeats; ++r) {
    for (int e = 0; e < c.epochs * c.minibatches; ++e) {
      const torch::Tensor loss = (net->actor->forward(x) - a).pow(2).mean() + net->critic->forward(xc).pow(2).mean();
      opt.zero_grad();
      loss.backward();
      opt.step();
    }
  }
  return static_cast<double>(total) * repeats / seconds(t0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"PPO update and rollout speed"};
  int envs = 48, steps = 24, repeats = 5, torch_threads = 2;
  rl::PpoConfig config;
  app.add_option("--envs", envs, "environments per batch");
  app.add_option("--steps", steps, "steps per environment per batch");
  app.add_option("--epochs", config.epochs, "PPO epochs");
  app.add_option("--minibatches", config.minibatches, "PPO minibatches");
  app.add_option("--repeats", repeats, "updates timed");
  app.add_option("--torch-threads", torch_threads, "libtorch intra-op threads");
  CLI11_PARSE(app, argc, argv);
  torch::set_num_threads(torch_threads);
  const int obs = static_cast<int>(sc::Layout(sc::Ablation{}).dim()), priv = rl::RolloutEngine::priv_dim();
  const rl::Batch batch = random_batch(envs, steps, obs, priv);
  rl::Ppo ppo(config, obs, priv, 29, 1);
  sc::RunningNormalizer on(static_cast<std::size_t>(obs)), pn(static_cast<std::size_t>(priv));
  ppo.update(batch, on, pn);  // warm-up (allocator, thread pool)
  bare_samples_per_s(config, obs, priv, static_cast<std::int64_t>(batch.samples()), 1);
  double ppo_rate = 0, bare = 0;
  for (int round = 0; round < 2; ++round) {  // interleaved, so drift on a shared machine hits both
    const auto t0 = Clock::now();
    for (int r = 0; r < repeats; ++r) ppo.update(batch, on, pn);
    ppo_rate += static_cast<double>(batch.samples()) * repeats / seconds(t0) / 2;
    bare += bare_samples_per_s(config, obs, priv, static_cast<std::int64_t>(batch.samples()), repeats) / 2;
  }
  std::printf("| PPO update, %d samples, %d epochs x %d minibatches, [512,256,128], %d torch threads | %.0f samples/s | %.2f of bare |\n",
              static_cast<int>(batch.samples()), config.epochs, config.minibatches, torch_threads, ppo_rate, ppo_rate / bare);
  std::printf("| bare forward + backward + Adam, same networks and minibatches | %.0f samples/s | 1.00 |\n", bare);
  scenebot::bench::report_ratio("ppo", "PPO update samples/s vs bare forward+backward+Adam", ppo_rate / bare, "bare forward + backward + Adam", 0.8);

  const auto clip = scenebot::data::shared_data_file("g1_lafan1_csv/walk1_subject1.csv");
  if (!clip) {
    std::printf("rollout rows skipped: shared data not found (set SCENEBOT_DATA)\n");
    return 0;
  }
  rl::TrainConfig tc;
  tc.source = "bench";
  rl::ClipConfig walk;
  walk.name = "walk1";
  walk.motion = *clip;
  walk.fps = 30;
  walk.end_s = 12;
  tc.motions.push_back(walk);
  rl::MotionLibrary library(rl::load_clips(tc), 1);
  const sc::Policy policy = ppo.export_policy(on, sc::Ablation{});
  double one = 0;
  for (int threads : {1, 2}) {
    rl::RolloutEngine engine(tc, library, envs, threads, 1);
    engine.collect(policy, 1, 4);
    const auto t0 = Clock::now();
    const rl::Batch b = engine.collect(policy, 1, steps * 2);
    const double rate = static_cast<double>(b.samples()) / seconds(t0);
    if (threads == 1) one = rate;
    std::printf("| rollout, %d envs, Eigen policy, %d thread(s) | %.0f steps/s | %.2fx one thread |\n", envs, threads, rate, rate / one);
    if (threads == 2) scenebot::bench::report_ratio("ppo", "rollout engine steps/s, 2 threads vs 1", rate / one, "the rollout engine on 1 thread");
  }
  return 0;
}
