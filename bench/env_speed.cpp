// Training-environment speed: physics steps per second through TrackingEnv (PD, 4 steps per
// action, rewards, observation) beside a bare mj_step loop with the same PD on the same model in
// the same run (goal: at most 15 % overhead); and 1 vs 2 worker threads of the vector env.
#include <CLI/CLI.hpp>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/sim/vector_env.hpp"
#include "report.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
using Clock = std::chrono::steady_clock;

scenebot::motion::RobotMotion standing(int frames) {
  scenebot::motion::RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < frames; ++f) {
    scenebot::motion::JointVector q;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) q[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
    m.joint_pos.push_back(q);
    m.root_pos_w.emplace_back(0.0, 0.0, 0.7842);
    m.root_quat_w.emplace_back(Eigen::Quaterniond::Identity());
  }
  return m;
}

// The same physics as the environment with zero actions (training-gain PD on the default pose,
// clamped torques, a reset when the pelvis drops 0.25 m, as the fall termination does), in a
// plain loop: the floor the environment adds to.
double bare_steps_per_s(int steps) {
  auto m = scenebot::sim::load_model(g1::asset_path("g1_flat.xml"));
  auto d = scenebot::sim::make_data(m.get());
  const double z0 = d->qpos[2];
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) {
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const double q = d->qpos[7 + j], dq = d->qvel[6 + j];
      const double tau = g1::training_kp(j) * (g1::kJoints[j].default_rad - q) - g1::training_kd(j) * dq;
      d->ctrl[j] = std::clamp(tau, -g1::kJoints[j].effort_nm, g1::kJoints[j].effort_nm);
    }
    mj_step(m.get(), d.get());
    if (k % 4 == 3 && std::abs(d->qpos[2] - z0) > 0.25) {
      mj_resetDataKeyframe(m.get(), d.get(), 0);
      mj_forward(m.get(), d.get());
    }
  }
  return steps / std::chrono::duration<double>(Clock::now() - t0).count();
}

double env_steps_per_s(int policy_steps) {
  scenebot::sim::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(500), {});
  const std::vector<float> zero(29, 0.0f);
  const auto t0 = Clock::now();
  for (int k = 0; k < policy_steps; ++k) {
    if (env.step(zero).termination != scenebot::sim::Termination::kNone) env.reset(0);
  }
  return 4.0 * policy_steps / std::chrono::duration<double>(Clock::now() - t0).count();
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-env: training-environment physics steps/s beside a bare mj_step loop"};
  int steps = 4000;
  app.add_option("--policy-steps", steps, "policy steps per measurement")->check(CLI::Range(100, 1000000));
  CLI11_PARSE(app, argc, argv);
  const double bare = bare_steps_per_s(4 * steps);
  const double env = env_steps_per_s(steps);
  std::printf("| loop | physics steps/s | vs bare mj_step |\n|---|---|---|\n");
  std::printf("| bare mj_step + PD | %.0f | 1.00 |\n", bare);
  std::printf("| TrackingEnv (PD, rewards, observation) | %.0f | %.2f (overhead %.0f %%, goal <= 15 %%) |\n", env, env / bare,
              100.0 * (bare / env - 1.0));
  const double v1 = vector_steps_per_s(4, 1, steps / 4), v2 = vector_steps_per_s(4, 2, steps / 4);
  std::printf("| VectorEnv, 4 envs, 1 thread | %.0f | %.2f |\n", v1, v1 / bare);
  std::printf("| VectorEnv, 4 envs, 2 threads | %.0f | %.2f (x%.2f over 1 thread) |\n", v2, v2 / bare, v2 / v1);
  scenebot::bench::report_ratio("env", "TrackingEnv steps/s vs bare mj_step + PD (overhead <= 15 %)", env / bare, "bare mj_step + PD", 1 / 1.15);
  scenebot::bench::report_ratio("env", "VectorEnv 2 threads vs 1 thread", v2 / v1, "VectorEnv, 1 thread");
  return 0;
}
