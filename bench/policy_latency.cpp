// The deployed policy's step (issue #7: input-to-publish p99 <= 200 us): PolicyRunner::step
// (observation from the shared table, the exported actor on Eigen, targets) beside the bare actor
// forward pass on a ready observation, in the same run; scenebot-policy reports the same step
// measured from its input callback to its publish in its heartbeat and at exit.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "scenebot/services/policy_runner.hpp"
#include "report.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}
}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : SCENEBOT_SOURCE_DIR "/trainer/policies/stand/policy.safetensors";
  const auto policy = scenebot::control::Policy::load(path);
  scenebot::services::PolicyRunner runner(policy);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 0.05);
  scenebot::msg::ReferenceFrame ref;
  ref.root_quat_wxyz = {1, 0, 0, 0};
  ref.root_pos_w = {0, 0, 0.78f};
  ref.head_b.quat_wxyz = ref.left_wrist_b.quat_wxyz = ref.right_wrist_b.quat_wxyz = {1, 0, 0, 0};
  const int steps = 20000;
  std::vector<double> step_us, bare_us;
  std::vector<float> obs(static_cast<std::size_t>(policy.obs_dim()), 0.1f), act(29);
  scenebot::msg::JointTargets out;
  for (int i = 0; i < steps; ++i) {
    scenebot::control::RobotState s;
    for (int j = 0; j < 29; ++j) s.q[j] = n(rng);
    s.root_pos_w = Eigen::Vector3d(n(rng), n(rng), 0.78);
    const auto t0 = Clock::now();
    runner.step(s, ref, out);
    const auto t1 = Clock::now();
    obs[static_cast<std::size_t>(i % policy.obs_dim())] = static_cast<float>(n(rng));
    policy.act(obs, act);
    const auto t2 = Clock::now();
    step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    bare_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
  }
  std::printf("| policy step (observation + actor + targets), [512,256,128] | p50 %.1f us | p99 %.1f us |\n", pct(step_us, 0.5), pct(step_us, 0.99));
  std::printf("| bare actor forward on a ready observation | p50 %.1f us | p99 %.1f us |\n", pct(bare_us, 0.5), pct(bare_us, 0.99));
  std::printf("step p99 / bare p99 = %.2f; goal: input-to-publish p99 <= 200 us\n", pct(step_us, 0.99) / pct(bare_us, 0.99));
  scenebot::bench::report_ratio("policy", "policy step p99 vs bare actor forward p99", pct(step_us, 0.99) / pct(bare_us, 0.99), "bare actor forward");
  return 0;
}
