// The training environment: reward terms at their maximum on the reference itself, terminations,
// observation size, determinism, bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/sim/start_sampler.hpp"
#include "scenebot/sim/vector_env.hpp"

#include <numeric>

namespace {

namespace g1 = scenebot::robot::g1;
namespace ss = scenebot::sim;
using scenebot::motion::RobotMotion;

RobotMotion standing(int frames, double sway_m = 0.0) {
  RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < frames; ++f) {
    scenebot::motion::JointVector q;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) q[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
    q[15] = 0.3 * std::sin(0.1 * f);  // a waving left shoulder
    m.joint_pos.push_back(q);
    m.root_pos_w.emplace_back(sway_m * std::sin(0.05 * f), 0.0, 0.7842);
    m.root_quat_w.emplace_back(Eigen::Quaterniond::Identity());
  }
  return m;
}

}  // namespace

TEST(TrackingEnv, TheReferenceItselfScoresEveryTrackingTermAtItsMaximum) {
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(100, 0.05), {});
  EXPECT_EQ(env.observation().size(), env.layout().dim());
  for (int f : {1, 37, 98}) {  // inside the clip: central differences on both sides
    const ss::StepResult r = env.score_reference(f);
    for (int t = ss::kRootOrientation; t <= ss::kBodyAngVel; ++t) {
      // velocities come from finite differences of the same reference: equal up to their error
      EXPECT_NEAR(r.terms[static_cast<std::size_t>(t)], ss::kRewardSpecs[static_cast<std::size_t>(t)].weight, 1e-4)
          << ss::reward_term_name(t) << " at frame " << f;
    }
    EXPECT_EQ(r.terms[ss::kJointLimit], 0.0);
    EXPECT_EQ(r.terms[ss::kActionRate], 0.0);
    EXPECT_EQ(r.terms[ss::kUndesiredContacts], 0.0);  // only the soles touch the floor
    EXPECT_NE(r.termination, ss::Termination::kFall);
  }
}

TEST(TrackingEnv, LeavingTheReferenceScoresLess) {
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(100), {});
  env.reset(10);
  std::vector<float> fling(29, 0.0f);
  for (int j : {15, 16, 18, 22, 23, 25}) fling[static_cast<std::size_t>(j)] = 4.0f;  // arms far off their reference
  ss::StepResult r;
  for (int k = 0; k < 10; ++k) r = env.step(fling);
  std::printf("arms off the reference for 0.2 s: body position %.3f, body orientation %.3f (max 1.0)\n",
              r.terms[ss::kBodyPosition], r.terms[ss::kBodyOrientation]);
  EXPECT_LT(r.terms[ss::kBodyOrientation], 0.9);
  EXPECT_LT(r.terms[ss::kBodyPosition], 0.99);
  EXPECT_EQ(r.terms[ss::kActionRate], 0.0);  // the same action as the step before: no rate penalty
}

TEST(TrackingEnv, TrainingGainsAloneFallAndTheEpisodeEnds) {
  // DESIGN.md: with the training gains the G1 is an inverted pendulum; zero actions must fall
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(500), {});
  env.reset(0);
  const std::vector<float> zero(29, 0.0f);
  int steps = 0;
  ss::Termination end = ss::Termination::kNone;
  double first_reward = 0;
  while (end == ss::Termination::kNone && steps < 499) {
    const ss::StepResult r = env.step(zero);
    if (steps == 0) first_reward = r.reward;
    end = r.termination;
    ++steps;
  }
  std::printf("zero actions: %s after %d policy steps (%.2f s); first reward %.3f\n",
              end == ss::Termination::kFall ? "fell" : "no fall", steps, steps / 50.0, first_reward);
  EXPECT_EQ(end, ss::Termination::kFall);
  EXPECT_GT(steps, 5);          // not at once: it starts on the reference
  EXPECT_GT(first_reward, 4.0); // near the 5.0 tracking maximum at the start
}

TEST(TrackingEnv, TheRootAssistHoldsUpWhatTheTrainingGainsAloneDropAndLetsGoAtZero) {
  ss::EnvOptions o;
  o.root_assist = 1.0;
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(500, 0.1), {}, o);
  env.reset(0);
  const std::vector<float> zero(29, 0.0f);
  double worst_m = 0;
  int steps = 0;
  for (; steps < 300; ++steps) {
    const ss::StepResult r = env.step(zero);
    if (r.termination != ss::Termination::kNone) break;
    const double* q = env.robot().data()->qpos;
    const double x_ref = 0.1 * std::sin(0.05 * env.frame());
    worst_m = std::max(worst_m, std::hypot(q[0] - x_ref, q[1], q[2] - 0.7842));
  }
  std::printf("root assist 1.0, zero actions: %d of 300 steps up, root within %.1f cm of a swaying reference\n", steps,
              100 * worst_m);
  EXPECT_EQ(steps, 300);
  EXPECT_LT(worst_m, 0.10);
  env.set_root_assist(0);
  for (int j = 0; j < 6; ++j) EXPECT_EQ(env.robot().data()->xfrc_applied[6 * 1 + j], 0.0);  // the pelvis is body 1
  int fall = 0;
  while (fall < 190 && env.step(zero).termination == ss::Termination::kNone) ++fall;
  std::printf("then without it: fell after %d steps\n", fall);
  EXPECT_LT(fall, 190);
  EXPECT_THROW(env.set_root_assist(-1), std::invalid_argument);
}

TEST(TrackingEnv, SameActionsGiveTheSameRewards) {
  ss::TrackingEnv a(g1::asset_path("g1_flat.xml"), standing(100), {});
  ss::TrackingEnv b(g1::asset_path("g1_flat.xml"), standing(100), {});
  std::vector<float> action(29, 0.0f);
  for (int k = 0; k < 30; ++k) {
    action[3] = 0.2f * std::sin(0.3f * k);
    const auto ra = a.step(action), rb = b.step(action);
    ASSERT_EQ(ra.reward, rb.reward) << "step " << k;
  }
}

TEST(TrackingEnv, BadInputIsRefusedByName) {
  RobotMotion slow = standing(50);
  slow.fps = 30;
  try {
    ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), slow, {});
    FAIL() << "30 Hz accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("50 Hz"), std::string::npos) << e.what();
  }
  std::vector<std::array<std::uint8_t, 10>> labels(3);
  EXPECT_THROW(ss::TrackingEnv(g1::asset_path("g1_flat.xml"), standing(50), labels), std::invalid_argument);
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(50), {});
  EXPECT_THROW(env.step(std::vector<float>(12, 0.0f)), std::invalid_argument);
}

TEST(VectorEnv, ResultsDoNotDependOnTheThreadCount) {
  auto make = [](int i) {
    return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), standing(120, 0.01 * i), std::vector<std::array<std::uint8_t, 10>>{}, ss::EnvOptions{});
  };
  ss::VectorEnv one(4, make, 1), two(4, make, 2);
  std::vector<float> actions(4 * 29, 0.0f);
  int resets = 0;
  for (int k = 0; k < 60; ++k) {
    for (int e = 0; e < 4; ++e) actions[static_cast<std::size_t>(e * 29 + 3)] = 0.1f * std::sin(0.2f * (k + e));
    const auto& ra = one.step(actions);
    const auto& rb = two.step(actions);
    for (int e = 0; e < 4; ++e) {
      ASSERT_EQ(ra[static_cast<std::size_t>(e)].reward, rb[static_cast<std::size_t>(e)].reward) << "env " << e << " step " << k;
      resets += ra[static_cast<std::size_t>(e)].termination != ss::Termination::kNone;
    }
  }
  EXPECT_GT(resets, 0);  // the training gains alone fall within 60 steps: episodes ended and restarted
  EXPECT_THROW(one.step(std::vector<float>(29, 0.0f)), std::invalid_argument);
}

TEST(StartSampler, StartsWhereThePolicyFails) {
  ss::StartSampler sampler(1000, 7);  // 20 bins of 50 frames
  for (double p : sampler.probabilities()) EXPECT_NEAR(p, 0.05, 1e-12);  // uniform before any report
  // episodes fail only around frame 700 (bin 14); everywhere else they time out
  for (int round = 0; round < 5; ++round) {
    for (int k = 0; k < 200; ++k) {
      const int start = sampler.sample();
      const bool hard = start < 700 && start > 500;
      sampler.report(start, hard ? 700 : 999, hard);
    }
    sampler.update();
  }
  const auto& p = sampler.probabilities();
  EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-9);
  EXPECT_GT(p[14], 0.3);                   // the failing bin dominates
  EXPECT_GT(p[13], p[12]);                 // bins just before a failure share its blame
  EXPECT_NEAR(p[2], 0.1 / 20, 1e-9);       // the rest keep the uniform floor
  int in_hard = 0;
  for (int k = 0; k < 1000; ++k) in_hard += sampler.bin_of(sampler.sample()) >= 11;
  EXPECT_GT(in_hard, 600);
  ss::StartSampler a(1000, 42), b(1000, 42);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(a.sample(), b.sample());  // deterministic for a seed
  EXPECT_THROW(ss::StartSampler(0, 1), std::invalid_argument);
}

TEST(TrackingEnv, DomainRandomizationIsDrawnFromItsRangesAndSeed) {
  ss::EnvOptions options;
  options.randomization.enabled = true;
  options.randomization.push_interval_s = {0.2, 0.4};
  std::vector<double> frictions;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    options.randomization.seed = seed;
    ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(200), {}, options);
    frictions.push_back(env.floor_friction());
    EXPECT_GE(env.floor_friction(), 0.6 * 1.0 - 1e-12);  // the floor's friction is 1.0 before scaling
    EXPECT_LE(env.floor_friction(), 1.2 * 1.0 + 1e-12);
    EXPECT_GE(env.action_delay(), 0);
    EXPECT_LE(env.action_delay(), 1);
    const std::vector<float> zero(29, 0.0f);
    for (int k = 0; k < 50; ++k) env.step(zero);  // 1 s: pushes every 0.2-0.4 s
    EXPECT_GE(env.pushes(), 2) << "seed " << seed;
  }
  EXPECT_NE(frictions[0], frictions[1]);  // seeds differ
  options.randomization.seed = 9;
  ss::TrackingEnv a(g1::asset_path("g1_flat.xml"), standing(200), {}, options);
  ss::TrackingEnv b(g1::asset_path("g1_flat.xml"), standing(200), {}, options);
  const std::vector<float> zero(29, 0.0f);
  for (int k = 0; k < 40; ++k) ASSERT_EQ(a.step(zero).reward, b.step(zero).reward) << "step " << k;
}
