// The deployed policy's 50 Hz step allocates nothing and gives the batch path's actions; the
// latency histogram's percentiles stay within half a bin of the true sample; the step grid keeps
// 50 Hz under jittered inputs. This binary counts
// every operator new (replaced below), so it holds only these tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "scenebot/core/latency_histogram.hpp"
#include "scenebot/core/rate_grid.hpp"
#include "scenebot/services/policy_runner.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// the replaced pair allocates with malloc and frees with free (GCC cannot see that they match)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

namespace sc = scenebot::control;
namespace g1 = scenebot::robot::g1;
namespace msg = scenebot::msg;

#ifndef SCENEBOT_SOURCE_DIR
#error "SCENEBOT_SOURCE_DIR must name the source tree"
#endif

TEST(PolicyStep, AllocatesNothingAndMatchesTheBatchPath) {
  const sc::Policy policy = sc::Policy::load(SCENEBOT_SOURCE_DIR "/trainer/policies/stand/policy.safetensors");
  scenebot::services::PolicyRunner runner(policy);
  sc::RobotState state;
  state.root_pos_w = Eigen::Vector3d(0.1, -0.2, 0.76);
  state.root_quat_w = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  msg::ReferenceFrame ref;
  ref.root_quat_wxyz = {1, 0, 0, 0};
  ref.root_pos_w = {0, 0, 0.78f};
  ref.head_b.quat_wxyz = ref.left_wrist_b.quat_wxyz = ref.right_wrist_b.quat_wxyz = {1, 0, 0, 0};
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) ref.joint_pos[j] = static_cast<float>(g1::kJoints[j].default_rad);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  msg::JointTargets out;
  ASSERT_TRUE(runner.step(state, ref, out));  // first step outside the count (nothing should be lazy, though)
  const long before = g_allocations.load();
  int steps = 0;
  for (int i = 0; i < 500; ++i) {
    for (Eigen::Index j = 0; j < state.q.size(); ++j) state.q[j] = g1::kJoints[static_cast<std::size_t>(j)].default_rad + noise(rng);
    steps += runner.step(state, ref, out);
  }
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(steps, 500);
  EXPECT_EQ(allocations, 0) << "the policy step allocated " << allocations << " times in 500 steps";

  // the single-sample path (workspace) and the batch path (matrices) give the same actions
  std::vector<float> obs(static_cast<std::size_t>(policy.obs_dim()));
  for (float& v : obs) v = static_cast<float>(noise(rng) * 10);
  std::vector<float> one(29);
  policy.act(obs, one);
  const Eigen::MatrixXf batch = policy.act(Eigen::Map<const Eigen::MatrixXf>(obs.data(), policy.obs_dim(), 1));
  for (int j = 0; j < 29; ++j) EXPECT_NEAR(one[static_cast<std::size_t>(j)], batch(j, 0), 1e-5f) << "joint " << j;
}

TEST(LatencyHistogram, PercentilesWithinHalfABinOfTheSortedSamples) {
  scenebot::core::LatencyHistogram h;
  EXPECT_EQ(h.percentile(0.99), 0.0);
  std::mt19937 rng(5);
  std::lognormal_distribution<double> latency(std::log(300.0), 0.6);  // us: 300 typical, a long tail
  std::vector<double> samples(20000);
  for (double& us : samples) us = latency(rng);
  const long before = g_allocations.load();
  for (const double us : samples) h.add(us);
  EXPECT_EQ(g_allocations.load() - before, 0);
  std::sort(samples.begin(), samples.end());
  EXPECT_EQ(h.count(), 20000u);
  for (const double p : {0.5, 0.9, 0.99, 0.999}) {
    const double truth = samples[static_cast<std::size_t>(p * (samples.size() - 1))];
    EXPECT_NEAR(h.percentile(p) / truth, 1.0, 0.045) << "p" << p;
  }
  EXPECT_EQ(h.max_us(), samples.back());
  h.add(1e12);  // past the last bin: counted there, not out of bounds
  h.add(-5);
  EXPECT_EQ(h.count(), 20002u);
  h.clear();
  EXPECT_EQ(h.count(), 0u);
}

// 500 Hz inputs (the bridge's joint states), each delivered late by 0-8 ms (a loaded machine, the
// callbacks in bursts): the grid steps 50 times a second, never closer than the inputs allow; a
// 100 ms stall costs those steps without a burst of catch-up steps after it.
TEST(RateGrid, FiftyHertzOnJitteredFiveHundredHertzInputs) {
  using Clock = std::chrono::steady_clock;
  using std::chrono::microseconds;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> late_us(0, 8000);
  const Clock::time_point t0{};
  std::vector<Clock::time_point> arrivals;
  for (int i = 0; i < 5000; ++i) arrivals.push_back(t0 + microseconds(2000 * i + late_us(rng)));  // 10 s
  std::sort(arrivals.begin(), arrivals.end());  // delivered in order
  auto steps_of = [&](const std::vector<Clock::time_point>& in) {
    scenebot::core::RateGrid<Clock> g(microseconds(20000));
    std::vector<Clock::time_point> steps;
    for (const auto t : in) {
      if (!g.due(t)) continue;
      g.stepped(t);
      steps.push_back(t);
    }
    return steps;
  };
  const auto steps = steps_of(arrivals);
  EXPECT_NEAR(static_cast<double>(steps.size()), 500.0, 1.0);
  // the old rule (a step one period after the last) under the same jitter: fewer steps
  int old_rule = 0;
  Clock::time_point last{};
  for (const auto t : arrivals) {
    if (old_rule > 0 && t - last < microseconds(19600)) continue;
    last = t;
    ++old_rule;
  }
  EXPECT_LT(old_rule, 480);
  // a stall: no inputs from 4.0 to 4.1 s, then the queued ones at once
  std::vector<Clock::time_point> stalled;
  for (const auto t : arrivals) stalled.push_back(t > t0 + microseconds(4000000) && t < t0 + microseconds(4100000) ? t0 + microseconds(4100000) : t);
  const auto after_stall = steps_of(stalled);
  int at_release = 0;
  for (const auto t : after_stall) at_release += t == t0 + microseconds(4100000);
  EXPECT_EQ(at_release, 1);  // one step when the inputs come back, not five
  EXPECT_NEAR(static_cast<double>(after_stall.size()), 495.0, 2.0);
}

}  // namespace
