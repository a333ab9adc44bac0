// scenebot-bench-mpc: the sampling MPC's time per replan (sim::TrackingMpc: copy the plant's state
// into a rollout environment, step it over the horizon with rewards and observations, pick the best
// plan) against a bare batch of the same rollouts in the same run: mj_copyData of the plant's
// data, then the same number of mj_step calls with the same PD law, on the same threads. The ratio
// is the controller's overhead around MuJoCo; "x real time" is ms per replan over the 20 ms a
// 50 Hz controller has.
#include <CLI/CLI.hpp>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "report.hpp"
#include "scenebot/core/thread_pool.hpp"
#include "scenebot/motion/standing.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/tracking_mpc.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
namespace ss = scenebot::sim;
using Clock = std::chrono::steady_clock;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-mpc: the sampling MPC's time per replan, beside a bare batch of the same MuJoCo rollouts"};
  ss::MpcOptions o;
  int replans = 30;
  app.add_option("--rollouts", o.rollouts, "candidate plans per replan")->capture_default_str();
  app.add_option("--horizon", o.horizon_s, "lookahead, s")->capture_default_str();
  app.add_option("--threads", o.threads, "rollout threads")->capture_default_str();
  app.add_option("--replans", replans, "replans to time")->check(CLI::Range(1, 10000))->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const std::string scene = g1::asset_path("g1_flat.xml");
  const auto reference = scenebot::motion::standing_motion(replans + 60, 0.3);
  ss::EnvOptions env;
  env.action_rule = scenebot::control::ActionRule::kReferenceOffset;
  const std::vector<std::array<std::uint8_t, scenebot::control::kNumLabels>> labels;
  ss::TrackingMpc mpc([&] { return std::make_unique<ss::TrackingEnv>(scene, reference, labels, env); }, o);
  ss::TrackingEnv plant(scene, reference, labels, env);
  plant.reset(0);
  std::vector<float> action(29);
  const auto t0 = Clock::now();
  for (int r = 0; r < replans; ++r) {
    mpc.plan(plant, action);
    plant.step(action);
  }
  const double mpc_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / replans;
  const double steps_per_replan = static_cast<double>(mpc.stats().rollout_steps) / static_cast<double>(mpc.stats().replans);

  // the bare batch: the same rollouts' physics, nothing else
  scenebot::sim::ModelPtr model = scenebot::sim::load_model(scene);
  std::vector<scenebot::sim::DataPtr> data;
  for (int t = 0; t < o.threads; ++t) data.push_back(scenebot::sim::make_data(model.get()));
  scenebot::sim::DataPtr start = scenebot::sim::make_data(model.get());
  mj_forward(model.get(), start.get());
  scenebot::core::ThreadPool pool(o.threads);
  const int physics_steps = static_cast<int>(std::lround(steps_per_replan / o.rollouts * scenebot::control::kDecimation));
  const mjModel* m = model.get();
  const auto t1 = Clock::now();
  for (int r = 0; r < replans; ++r) {
    pool.parallel_for(o.rollouts, [&](int c) {
      mjData* d = data[static_cast<std::size_t>(c % o.threads)].get();
      mj_copyData(d, m, start.get());
      for (int k = 0; k < physics_steps; ++k) {
        for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
          const int q = m->jnt_qposadr[j + 1], v = m->jnt_dofadr[j + 1];
          d->ctrl[j] = g1::training_kp(j) * (g1::kJoints[j].default_rad - d->qpos[q]) - g1::training_kd(j) * d->qvel[v];
        }
        mj_step(m, d);
      }
    });
  }
  const double bare_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count() / replans;
  const double ratio = mpc_ms / bare_ms;
  const double real_time = mpc_ms / (1000.0 / scenebot::control::kPolicyHz);
  std::printf("| loop | ms per replan | vs bare | x real time (20 ms) |\n|---|---|---|---|\n");
  std::printf("| bare batch: mj_copyData + %d x %d mj_step + PD, %d thread(s) | %.2f | 1.00 | %.1f |\n", o.rollouts, physics_steps,
              o.threads, bare_ms, bare_ms / 20.0);
  std::printf("| TrackingMpc: %d rollouts x %.2f s (%.0f env steps per replan) | %.2f | %.2f | %.1f (goal <= 10) |\n", o.rollouts,
              o.horizon_s, steps_per_replan, mpc_ms, ratio, real_time);
  scenebot::bench::report_ratio("mpc", "time per replan vs bare batch of the same rollouts", ratio, "mj_copyData + mj_step + PD");
  scenebot::bench::report_ratio("mpc", "time per replan vs 20 ms (x real time)", real_time, "a 50 Hz step", NAN, 10.0);
  return 0;
}
