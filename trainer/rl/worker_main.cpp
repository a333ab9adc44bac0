// scenebot-worker: a rollout worker for `scenebot train` with `workers: N`, on any host of the DDS
// domain. It steps its own vector of tracking environments (the training config's clips) with the
// newest policy weights (latched on rt/scenebot/rollout/weights), answers every rollout request
// with one TrajectoryBatch_ tagged with the request's iteration and weights version, and keeps its
// episodes running between requests. No libtorch: the policy runs on Eigen.
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <thread>

#include "scenebot/rl/config.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/rl/wire.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
struct Options {
  st::ServiceFlags service;  ///< its config is the training config
  std::string name, ablation;
  int envs = 0, threads = 1;
  long long seed = -1;
};

int run(const Options& o) {
  // the one rule: flags, then the environment, then the training config's transport section
  st::Service service("worker", o.service);
  scenebot::rl::TrainConfig c = scenebot::rl::load_train_config(o.service.config);
  c.transport = service.transport();
  if (!o.ablation.empty()) scenebot::rl::switch_on(c.env.ablation, o.ablation);
  const std::string name = o.name.empty() ? "worker-" + std::to_string(::getpid()) : o.name;
  const std::uint64_t seed = o.seed >= 0 ? static_cast<std::uint64_t>(o.seed) : std::hash<std::string>{}(name);
  scenebot::rl::MotionLibrary library(
      scenebot::rl::load_clips(c, (std::filesystem::temp_directory_path() / name).string()), seed);
  scenebot::rl::RolloutEngine engine(c, library, o.envs > 0 ? o.envs : c.envs, o.threads, seed);

  st::Participant& participant = service.participant();
  st::Subscriber<scenebot::msg::PolicyWeights> weights(participant, scenebot::topics::kRolloutWeights,
                                                       st::Qos::latched());
  st::Subscriber<scenebot::msg::RolloutRequest> requests(participant, scenebot::topics::kRolloutRequest,
                                                         st::Qos::latched());
  st::Publisher<scenebot::msg::TrajectoryBatch> batches(participant, scenebot::topics::kRolloutBatch, st::Qos::batch());
  std::printf("%s: %d envs on %d thread(s), %d clip(s), dds %s domain %d; waiting for the learner\n", name.c_str(),
              engine.num_envs(), o.threads, library.size(), std::string(st::to_string(c.transport.vendor)).c_str(),
              c.transport.domain_id);
  std::fflush(stdout);

  scenebot::msg::PolicyWeights w;
  scenebot::msg::RolloutRequest request;
  std::optional<scenebot::control::Policy> policy;
  std::uint32_t version = 0;
  std::uint64_t served_iteration = ~0ull;
  std::uint32_t served_attempt = 0;
  bool have_request = false;
  long answered = 0;
  while (!st::Service::stop_requested()) {
    service.beat(
        policy ? st::Lifecycle::kActive : st::Lifecycle::kInactive,
        std::to_string(answered) + " request(s) answered" + (policy ? "" : ", waiting for the learner's weights"));
    if (weights.take_latest(w)) {
      try {
        policy = scenebot::rl::policy_from_message(w);
        version = w.version;
      } catch (const std::exception& e) {
        spdlog::error("{}: {}", name, e.what());
      }
    }
    scenebot::msg::RolloutRequest r;
    if (requests.take_latest(r)) {
      request = r;
      have_request = true;
    }
    const bool fresh = have_request && (request.iteration != served_iteration || request.attempt != served_attempt);
    if (!fresh || !policy || version != request.policy_version) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    served_iteration = request.iteration;
    served_attempt = request.attempt;
    engine.set_root_assist(request.root_assist);
    const scenebot::rl::Batch b = engine.collect(*policy, version, static_cast<int>(request.steps_per_env));
    library.update();
    if (!batches.wait_for_subscribers(1, std::chrono::seconds(10))) {
      spdlog::warn("{}: no learner subscribed to batches", name);
      continue;
    }
    batches.publish(scenebot::rl::to_message(b, name, request.iteration));
    ++answered;
  }
  std::printf("%s: answered %ld request(s)\n", name.c_str(), answered);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-worker: rollouts for `scenebot train` over DDS"};
  Options o;
  app.add_option("config", o.service.config, "the training config (clips and environment settings)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--envs", o.envs, "environments (default: the config's envs)");
  app.add_option("--threads", o.threads, "threads stepping them")->check(CLI::Range(1, 256));
  app.add_option("--name", o.name, "worker name in batches and logs (default worker-PID)");
  app.add_option("--seed", o.seed, "random seed (default: from the name)");
  app.add_option("--ablation", o.ablation, "the learner's --ablation (the policy's inputs must match)")
      ->check(CLI::IsMember(scenebot::rl::kAblationNames));
  st::add_service_flags(app, o.service, "");
  return st::run_service(app, argc, argv, "worker", [&] { return run(o); });
}
