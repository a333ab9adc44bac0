// Training-environment speed: physics steps per second through TrackingEnv (PD, 4 steps per
// action, rewards, observation) beside a bare mj_step loop with the same PD on the same model in
// the same run (goal: at most 15 % overhead); and 1 vs 2 worker threads of the vector env.
// Like for like: both loops start from the same state (the environment's reset to reference
// frame 0) and restart from it on the same schedule (every kRestartSteps policy steps, before
// the zero-action robot falls), so they simulate the same states; the bare loop checks it by
// ending on the environment's pelvis height. Then the solver settings (MuJoCo's iterations and
// tolerance) on the bare loop, each with its state difference from the model's own settings.
// Last, resident memory per environment on one 30 s clip: each with its own reference, and
// sharing one (as training does, one per clip).
#include <CLI/CLI.hpp>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <unistd.h>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/sim/vector_env.hpp"
#include "report.hpp"
#include "scenebot/motion/standing.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
using Clock = std::chrono::steady_clock;

scenebot::motion::RobotMotion standing(int frames) { return scenebot::motion::standing_motion(frames); }

constexpr int kRestartSteps = 25;  // policy steps (0.5 s); the zero-action robot falls after about 0.7 s

struct Start {
  std::vector<double> qpos, qvel;
};

// The environment's start: reference frame 0 of the standing clip.
Start env_start() {
  scenebot::sim::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(500), {});
  env.reset(0);
  const mjData* d = env.robot().data();
  const mjModel* m = env.robot().model();
  return {{d->qpos, d->qpos + m->nq}, {d->qvel, d->qvel + m->nv}};
}

struct Loop {
  double steps_per_s = 0;
  double final_height_m = 0;  ///< the pelvis at the end: the same states or not
};

// The same physics as the environment with zero actions (training-gain PD on the default pose,
// clamped torques, the same start and restart schedule) in a plain loop: the floor the
// environment adds to. `iterations`/`tolerance` <= 0 keep the model's own solver settings.
Loop bare_loop(int policy_steps, const Start& start, int iterations = 0, double tolerance = 0) {
  auto m = scenebot::sim::load_model(g1::asset_path("g1_flat.xml"));
  auto d = scenebot::sim::make_data(m.get());
  if (iterations > 0) m->opt.iterations = iterations;
  if (tolerance > 0) m->opt.tolerance = tolerance;
  const auto restart = [&] {
    std::copy(start.qpos.begin(), start.qpos.end(), d->qpos);
    std::copy(start.qvel.begin(), start.qvel.end(), d->qvel);
    mju_zero(d->qacc_warmstart, m->nv);
    d->time = 0;
    mj_forward(m.get(), d.get());
  };
  restart();
  const auto t0 = Clock::now();
  for (int k = 0; k < policy_steps; ++k) {
    if (k > 0 && k % kRestartSteps == 0) restart();
    for (int s = 0; s < 4; ++s) {
      for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
        const double q = d->qpos[7 + j], dq = d->qvel[6 + j];
        const double tau = g1::training_kp(j) * (g1::kJoints[j].default_rad - q) - g1::training_kd(j) * dq;
        d->ctrl[j] = std::clamp(tau, -g1::kJoints[j].effort_nm, g1::kJoints[j].effort_nm);
      }
      mj_step(m.get(), d.get());
    }
  }
  return {4.0 * policy_steps / std::chrono::duration<double>(Clock::now() - t0).count(), d->qpos[2]};
}

Loop env_loop(int policy_steps) {
  scenebot::sim::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(500), {});
  const std::vector<float> zero(29, 0.0f);
  env.reset(0);
  const auto t0 = Clock::now();
  for (int k = 0; k < policy_steps; ++k) {
    if (k > 0 && k % kRestartSteps == 0) env.reset(0);
    env.step(zero);
  }
  return {4.0 * policy_steps / std::chrono::duration<double>(Clock::now() - t0).count(), env.robot().data()->qpos[2]};
}

double vector_steps_per_s(int envs, int threads, int policy_steps) {
  scenebot::sim::VectorEnv vec(
      envs, [](int) { return std::make_unique<scenebot::sim::TrackingEnv>(g1::asset_path("g1_flat.xml"), standing(500), std::vector<std::array<std::uint8_t, 10>>{}); },
      threads);
  const std::vector<float> actions(static_cast<std::size_t>(envs) * 29, 0.0f);
  const auto t0 = Clock::now();
  for (int k = 0; k < policy_steps; ++k) vec.step(actions);
  return 4.0 * policy_steps * envs / std::chrono::duration<double>(Clock::now() - t0).count();
}

double resident_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / 1e6;
}

// MB per environment of `count` on a 30 s standing clip, each stepped once (its memory touched).
double mb_per_env(int count, bool shared) {
  const double before = resident_mb();
  std::vector<std::unique_ptr<scenebot::sim::TrackingEnv>> envs;
  const std::vector<float> zero(29, 0.0f);
  for (int i = 0; i < count; ++i) {
    envs.push_back(shared && i > 0 ? std::make_unique<scenebot::sim::TrackingEnv>(g1::asset_path("g1_flat.xml"), envs[0]->reference())
                                   : std::make_unique<scenebot::sim::TrackingEnv>(g1::asset_path("g1_flat.xml"), standing(1500),
                                                                                  std::vector<std::array<std::uint8_t, 10>>{}));
    envs.back()->step(zero);
  }
  return (resident_mb() - before) / count;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-env: training-environment physics steps/s beside a bare mj_step loop"};
  int steps = 4000;
  app.add_option("--policy-steps", steps, "policy steps per measurement")->check(CLI::Range(100, 1000000));
  CLI11_PARSE(app, argc, argv);
  steps -= steps % kRestartSteps;  // both loops end on the same point of the schedule
  const Start start = env_start();
  // interleaved, best of 3 each: the machine's load drifts, a ratio of neighbours does not
  Loop bare, env;
  for (int r = 0; r < 3; ++r) {
    const Loop b = bare_loop(steps, start), e = env_loop(steps);
    if (b.steps_per_s > bare.steps_per_s) bare = b;
    if (e.steps_per_s > env.steps_per_s) env = e;
  }
  std::printf("| loop | physics steps/s | vs bare mj_step | pelvis at the end |\n|---|---|---|---|\n");
  std::printf("| bare mj_step + PD | %.0f | 1.00 | %.4f m |\n", bare.steps_per_s, bare.final_height_m);
  std::printf("| TrackingEnv (PD, rewards, observation) | %.0f | %.2f (overhead %.0f %%, goal <= 15 %%) | %.4f m |\n",
              env.steps_per_s, env.steps_per_s / bare.steps_per_s, 100.0 * (bare.steps_per_s / env.steps_per_s - 1.0),
              env.final_height_m);
  // MuJoCo's solver settings: speed, and how far the states move from the model's own settings
  std::printf("\n| solver (bare loop) | physics steps/s | vs the model's settings | pelvis at the end |\n|---|---|---|---|\n");
  for (const auto& [iterations, tolerance] : {std::pair{0, 0.0}, std::pair{20, 0.0}, std::pair{10, 0.0}, std::pair{0, 1e-6},
                                              std::pair{10, 1e-6}, std::pair{5, 1e-5}}) {
    Loop best;
    for (int r = 0; r < 2; ++r) {
      const Loop l = bare_loop(steps, start, iterations, tolerance);
      if (l.steps_per_s > best.steps_per_s) best = l;
    }
    std::printf("| iterations %s, tolerance %s | %.0f | %.2f | %.4f m (%+.1f mm) |\n",
                iterations > 0 ? std::to_string(iterations).c_str() : "model", tolerance > 0 ? std::to_string(tolerance).c_str() : "model",
                best.steps_per_s, best.steps_per_s / bare.steps_per_s, best.final_height_m,
                1000 * (best.final_height_m - bare.final_height_m));
  }
  const double shared = mb_per_env(128, true), own = mb_per_env(128, false);  // the smaller first: freed pages stay resident
  std::printf("\n| 128 environments on one 30 s clip | resident MB per environment |\n|---|---|\n");
  std::printf("| each with its own reference | %.2f |\n| sharing one reference (training) | %.2f (%.1fx less) |\n", own, shared, own / shared);
  const double v1 = vector_steps_per_s(4, 1, steps / 4), v2 = vector_steps_per_s(4, 2, steps / 4);
  std::printf("\n| vector env | physics steps/s | vs bare mj_step |\n|---|---|---|\n");
  std::printf("| VectorEnv, 4 envs, 1 thread | %.0f | %.2f |\n", v1, v1 / bare.steps_per_s);
  std::printf("| VectorEnv, 4 envs, 2 threads | %.0f | %.2f (x%.2f over 1 thread) |\n", v2, v2 / bare.steps_per_s, v2 / v1);
  scenebot::bench::report_ratio("env", "TrackingEnv steps/s vs bare mj_step + PD (overhead <= 15 %)", env.steps_per_s / bare.steps_per_s,
                                "bare mj_step + PD", 1 / 1.15);
  scenebot::bench::report_ratio("env", "VectorEnv 2 threads vs 1 thread", v2 / v1, "VectorEnv, 1 thread");
  return 0;
}
