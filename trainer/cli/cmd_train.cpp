// `scenebot train CONFIG`: PPO on the config's clips (trainer/include/scenebot/rl/config.hpp has the
// format). Resumes from OUTPUT/checkpoint.pt; Ctrl-C checkpoints and stops.
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>

#include "commands.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/trainer.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct TrainArgs {
  std::string config;
  std::string output;
  int iterations = 0;
  int max_iterations = 0;
  int workers = -1;
  int envs = 0;
  long long seed = -1;
  std::string ablation;
  std::string init_from;
  bool fresh = false;
};

int run_train(const TrainArgs& a) {
  scenebot::rl::TrainConfig c = scenebot::rl::load_train_config(a.config);
  if (!a.output.empty()) c.output = a.output;
  if (a.iterations > 0) c.iterations = a.iterations;
  if (a.workers >= 0) c.workers = a.workers;
  if (a.envs > 0) c.envs = a.envs;
  if (a.seed >= 0) c.seed = static_cast<std::uint64_t>(a.seed);
  if (!a.init_from.empty()) c.init_from = a.init_from;
  if (!a.ablation.empty()) scenebot::rl::switch_on(c.env.ablation, a.ablation);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  scenebot::rl::TrainOptions o;
  o.resume = !a.fresh;
  o.max_iterations = a.max_iterations;
  o.stop = &g_stop;
  const auto s = scenebot::rl::train(c, o);
  std::printf("trained iterations %d..%d of %d\n", s.first_iteration, s.iteration, c.iterations);
  std::printf("  mean reward   %.3f -> %.3f per step\n", s.first_mean_reward, s.last_mean_reward);
  std::printf("  success       %.2f (episodes that reached the clip end)\n", s.last_success);
  std::printf("  policy        %s\n  checkpoint    %s\n  metrics       %s\n", s.policy_path.c_str(),
              s.checkpoint_path.c_str(), s.metrics_path.c_str());
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_train_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd =
      app.add_subcommand("train", "Train the tracking policy with PPO (resumes from the output's checkpoint)");
  cmd->add_option("config", args->config, "training config (YAML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output, "output folder (overrides the config's)");
  cmd->add_option("--iterations", args->iterations, "total iterations (overrides the config's)");
  cmd->add_option("--max-iterations", args->max_iterations, "stop after this many iterations in this run");
  cmd->add_option("--workers", args->workers, "0: roll out in-process; N: wait for N scenebot-worker processes");
  cmd->add_option("--envs", args->envs, "in-process environments (overrides the config's)");
  cmd->add_option("--seed", args->seed,
                  "seed of the networks, the environments and the sampling (overrides the config's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--ablation", args->ablation,
                  "train with a switch of the paper's ablations on (the config's env field)")
      ->check(CLI::IsMember(scenebot::rl::kAblationNames));
  cmd->add_option("--init-from", args->init_from,
                  "start from another run's checkpoint.pt (overrides the config's init_from)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--fresh", args->fresh, "ignore an existing checkpoint (it is overwritten at the first save)");
  cmd->callback([args, &exit_code] { exit_code = run_train(*args); });
}

}  // namespace scenebot::cli
