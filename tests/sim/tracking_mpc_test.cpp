// The sampling MPC over the training environment: a rollout copy steps exactly as its plant, with
// its balance feedback the planner holds the G1 up where PD on the reference falls, and its actions
// follow the seed whatever the thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "scenebot/motion/standing.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/sim/tracking_mpc.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
namespace ss = scenebot::sim;
using scenebot::motion::RobotMotion;
using Labels = std::vector<std::array<std::uint8_t, scenebot::control::kNumLabels>>;

// The default pose with a waving left shoulder: with the training gains and no policy the G1 is
// an inverted pendulum on it and falls (TrackingEnv.TrainingGainsAloneFallAndTheEpisodeEnds).
RobotMotion standing(int frames) { return scenebot::motion::standing_motion(frames, 0.3); }

ss::EnvOptions mpc_env() {
  ss::EnvOptions o;
  o.action_rule = scenebot::control::ActionRule::kReferenceOffset;  // a zero plan is PD on the reference
  return o;
}

TEST(TrackingMpc, ARolloutCopyStepsExactlyAsItsPlant) {
  ss::EnvOptions o = mpc_env();
  o.start_noise.enabled = true;  // the copy must carry the random generator along (pushes below)
  o.pushes.enabled = true;
  o.pushes.interval_s = {0.05, 0.1};
  ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), standing(200), {}, o);
  ss::TrackingEnv copy(g1::asset_path("g1_flat.xml"), standing(200), {}, o);
  plant.reset(3);
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.3f);
  std::vector<float> action(29);
  for (int k = 0; k < 7; ++k) {
    for (float& a : action) a = noise(rng);
    plant.step(action);
  }
  copy.copy_state_from(plant);
  for (int k = 0; k < 12; ++k) {
    for (float& a : action) a = noise(rng);
    const ss::StepResult a = plant.step(action);
    const ss::StepResult b = copy.step(action);
    ASSERT_EQ(a.reward, b.reward) << "step " << k;
    ASSERT_EQ(a.termination, b.termination) << "step " << k;
    for (std::size_t i = 0; i < plant.observation().size(); ++i)
      ASSERT_EQ(plant.observation()[i], copy.observation()[i]) << "step " << k << ", input " << i;
  }
  EXPECT_EQ(plant.pushes(), copy.pushes());
  EXPECT_GT(plant.pushes(), 1);

  ss::TrackingEnv shorter(g1::asset_path("g1_flat.xml"), standing(150), {}, o);
  EXPECT_THROW(shorter.copy_state_from(plant), std::invalid_argument);
}

int steps_until_the_end(ss::TrackingEnv& plant, ss::TrackingMpc* mpc, ss::Termination& end) {
  plant.reset(0);
  std::vector<float> action(29, 0.0f);
  int steps = 0;
  for (end = ss::Termination::kNone; end == ss::Termination::kNone; ++steps) {
    if (mpc) mpc->plan(plant, action);
    end = plant.step(action).termination;
  }
  return steps;
}

// PD on the reference falls: the waving arm sags under the training gains until the wrist is
// 0.25 m under its reference (step 43). With the joint feedback the arm follows, but the ankles' PD
// is a third of m g h and the G1 tips over; every sampled plan on its own fell too (16 x 0.3 s reached
// step 56). With the balance feedback as well, the zero plan and the sampled plans stand to the end.
TEST(TrackingMpc, WithTheBalanceFeedbackTheStandingReferenceHoldsToTheEnd) {
  const RobotMotion reference = standing(150);  // 3 s
  const auto make = [&] {
    return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env());
  };
  ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), reference, {}, mpc_env());
  ss::Termination end{};
  const int pd_steps = steps_until_the_end(plant, nullptr, end);
  EXPECT_EQ(end, ss::Termination::kFall);
  EXPECT_LT(pd_steps, 100);

  struct Case {
    int rollouts;
    double noise, feedback, balance, temperature;
    bool holds;
  };
  for (const Case c : {Case{2, 0.0, 0.5, 0.0, 0.0, false}, Case{2, 0.0, 0.5, 1.0, 0.0, true},
                       Case{16, 0.2, 0.5, 1.0, 0.0, true}, Case{16, 0.2, 0.5, 1.0, 1.0, true}}) {
    ss::MpcOptions mo;
    mo.rollouts = c.rollouts;
    mo.horizon_s = 0.3;
    mo.knots = 3;
    mo.noise = c.noise;
    mo.feedback = c.feedback;
    mo.temperature = c.temperature;
    mo.balance = c.balance;
    ss::TrackingMpc mpc(make, mo);
    double pelvis_offset = 0;
    plant.reset(0);
    std::vector<float> action(29);
    int steps = 0;
    for (end = ss::Termination::kNone; end == ss::Termination::kNone; ++steps) {
      mpc.plan(plant, action);
      end = plant.step(action).termination;
      const auto* d = plant.robot().data();
      pelvis_offset =
          std::max(pelvis_offset, std::hypot(d->qpos[0], d->qpos[1]));  // the reference's pelvis stays at x = y = 0
    }
    const auto& s = mpc.stats();
    std::printf(
        "balance %.1f, feedback %.1f, %d x 0.3 s, noise %.1f, temperature %.1f: step %d (%s), pelvis at most %.1f "
        "mm off; PD alone falls at step %d; best plans: shifted %ld, zero %ld, noisy %ld\n",
        c.balance, c.feedback, c.rollouts, c.noise, c.temperature, steps,
        std::string(ss::termination_name(end)).c_str(), pelvis_offset * 1e3, pd_steps, s.best_counts[0],
        s.best_counts[1], s.best_counts[2]);
    EXPECT_EQ(s.replans, steps);
    if (!c.holds) {  // the joint feedback alone: the ankles are still a third of m g h
      EXPECT_EQ(end, ss::Termination::kFall);
      continue;
    }
    EXPECT_EQ(end, ss::Termination::kTimeOut) << c.rollouts << " rollouts, temperature " << c.temperature;
    EXPECT_EQ(steps, reference.num_frames() - 1);
    EXPECT_LT(pelvis_offset, 0.1);
    EXPECT_EQ(s.best_counts[0] + s.best_counts[1] + s.best_counts[2], steps);
    if (c.noise > 0) {
      EXPECT_GT(s.best_counts[2], 0);  // noise found better plans than the nominal at least once
    }
    EXPECT_GE(s.rollout_steps, static_cast<long>(steps) * c.rollouts);
  }
}

TEST(TrackingMpc, TheSeedAloneDecidesTheActionsWhateverTheThreads) {
  const RobotMotion reference = standing(100);
  std::vector<std::vector<float>> actions[2];
  for (const int threads : {1, 2}) {
    ss::MpcOptions mo;
    mo.rollouts = 8;
    mo.horizon_s = 0.1;
    mo.threads = threads;
    mo.seed = 7;
    ss::TrackingMpc mpc(
        [&] {
          return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env());
        },
        mo);
    ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), reference, {}, mpc_env());
    plant.reset(0);
    std::vector<float> action(29);
    for (int k = 0; k < 5; ++k) {
      mpc.plan(plant, action);
      plant.step(action);
      actions[threads - 1].push_back(action);
    }
  }
  EXPECT_EQ(actions[0], actions[1]);
}

// A prior policy under the plans: with no noise and no feedback every candidate is the zero plan,
// so the executed action is the policy's own at every step (the plans are residuals over it); a
// prior that does not take the environment's observations, or acts by another rule, is refused.
scenebot::control::Policy linear_policy(int obs_dim, scenebot::control::ActionRule rule, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 0.05f);
  scenebot::control::Mlp::Layer layer{scenebot::control::Mlp::Matrix(29, obs_dim), Eigen::VectorXf(29)};
  for (int i = 0; i < layer.weight.size(); ++i) layer.weight.data()[i] = n(rng);
  for (int i = 0; i < 29; ++i) layer.bias[i] = n(rng);
  return scenebot::control::Policy(scenebot::control::Ablation{}, std::vector<float>(obs_dim, 0.0f),
                                   std::vector<float>(obs_dim, 1.0f), scenebot::control::Mlp({layer}),
                                   std::vector<float>(29, -1.0f), rule);
}

TEST(TrackingMpc, UnderAPriorTheZeroPlanIsThePolicysAction) {
  const RobotMotion reference = standing(60);
  const auto make = [&] {
    return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env());
  };
  ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), reference, {}, mpc_env());
  const int obs = static_cast<int>(plant.observation().size());
  ss::MpcOptions mo;
  mo.rollouts = 4;
  mo.horizon_s = 0.1;
  mo.noise = 0;
  mo.feedback = 0;
  mo.balance = 0;
  mo.threads = 1;
  mo.prior = std::make_shared<const scenebot::control::Policy>(
      linear_policy(obs, scenebot::control::ActionRule::kReferenceOffset, 3));
  ss::TrackingMpc mpc(make, mo);
  plant.reset(0);
  std::vector<float> action(29), own(29);
  double largest = 0, size = 0;
  for (int k = 0; k < 10; ++k) {
    mpc.plan(plant, action);
    mo.prior->act(plant.observation(), own);
    for (int j = 0; j < 29; ++j) {
      largest = std::max(largest, static_cast<double>(std::abs(action[j] - own[j])));
      size = std::max(size, static_cast<double>(std::abs(own[j])));
    }
    plant.step(action);
  }
  EXPECT_EQ(largest, 0.0);
  EXPECT_GT(size, 0.01);  // the policy's actions are not zero: the test could tell them apart
  ss::MpcOptions wide = mo;
  wide.prior = std::make_shared<const scenebot::control::Policy>(
      linear_policy(obs + 1, scenebot::control::ActionRule::kReferenceOffset, 3));
  EXPECT_THROW(ss::TrackingMpc(make, wide), std::invalid_argument);
  ss::MpcOptions other = mo;
  other.prior = std::make_shared<const scenebot::control::Policy>(
      linear_policy(obs, scenebot::control::ActionRule::kDefaultOffset, 3));
  EXPECT_THROW(ss::TrackingMpc(make, other), std::invalid_argument);
}

// The suite's terrain rule in the return (MpcOptions::height_weight): a rollout loses weight x
// error / 0.2 m a step while the root is off the reference's height and ends like a fall once it
// is 0.2 m off. Here PD on the standing reference, with the environment's own fall rules out of
// the way, sinks until the rule ends it; the best return is that sum, computed by hand.
TEST(TrackingMpc, TheHeightTermCostsTheRootsSagAndEndsARolloutAt20cm) {
  const RobotMotion reference = standing(200);
  ss::EnvOptions loose = mpc_env();
  loose.fall_height_error_m = 10;
  loose.fall_tilt = 10;
  ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), reference, {}, loose);
  plant.reset(0);
  constexpr double kPenalty = 50;
  const auto by_hand = [&](double weight, int& steps, double& worst) {
    ss::TrackingEnv copy(g1::asset_path("g1_flat.xml"), plant.reference(), loose);
    copy.copy_state_from(plant);
    const std::vector<float> zeros(29, 0.0f);
    double ret = 0;
    worst = 0;
    for (steps = 1; steps <= 100; ++steps) {
      const ss::StepResult r = copy.step(zeros);
      const double error =
          std::abs(copy.robot().data()->qpos[2] - reference.root_pos_w[static_cast<std::size_t>(copy.frame())].z());
      worst = std::max(worst, error);
      EXPECT_EQ(r.termination, ss::Termination::kNone) << "step " << steps;
      if (weight > 0 && error >= 0.2) return ret - kPenalty;
      ret += r.reward - weight * error / 0.2;
    }
    return ret;
  };
  const auto best_return = [&](double weight) {
    ss::MpcOptions o{.rollouts = 2,
                     .horizon_s = 2.0,
                     .noise = 0,
                     .fall_penalty = kPenalty,
                     .feedback = 0,
                     .balance = 0,
                     .prior = nullptr,
                     .height_weight = weight,
                     .threads = 1};
    ss::TrackingMpc mpc(
        [&] { return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), plant.reference(), loose); }, o);
    std::vector<float> action(29);
    mpc.plan(plant, action);
    return mpc.stats().best_return;
  };
  int steps0 = 0, steps1 = 0;
  double worst0 = 0, worst1 = 0;
  const double free_return = by_hand(0, steps0, worst0), costed = by_hand(1, steps1, worst1);
  std::printf(
      "PD on the reference: root 0.2 m low after %d steps (%.3f m by 2 s); return %.3f without the term, %.3f with\n",
      steps1, worst0, free_return, costed);
  EXPECT_EQ(steps0, 101) << "without the term the rollout runs its 2 s";
  EXPECT_GT(worst0, 0.2) << "PD on the reference sinks";
  EXPECT_LT(steps1, 100) << "the term ends it at 0.2 m";
  EXPECT_NEAR(best_return(0), free_return, 1e-6);
  EXPECT_NEAR(best_return(1), costed, 1e-6);
  int steps3 = 0;
  double worst3 = 0;
  EXPECT_NEAR(best_return(3), by_hand(3, steps3, worst3), 1e-6);
  EXPECT_EQ(steps3, steps1);
}

TEST(TrackingMpc, OptionsOutOfRangeAreRefused) {
  const RobotMotion reference = standing(20);
  const auto make = [&] {
    return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env());
  };
  ss::MpcOptions one;
  one.rollouts = 1;
  EXPECT_THROW(ss::TrackingMpc(make, one), std::invalid_argument);
  ss::MpcOptions flat;
  flat.horizon_s = 0.001;
  EXPECT_THROW(ss::TrackingMpc(make, flat), std::invalid_argument);
  ss::MpcOptions knots;
  knots.knots = 1;
  EXPECT_THROW(ss::TrackingMpc(make, knots), std::invalid_argument);
  ss::MpcOptions cold;
  cold.temperature = -1;
  EXPECT_THROW(ss::TrackingMpc(make, cold), std::invalid_argument);
  for (const double bad : {-1.0, std::nan("")}) {
    ss::MpcOptions limp;
    limp.feedback = bad;
    EXPECT_THROW(ss::TrackingMpc(make, limp), std::invalid_argument);
    ss::MpcOptions tipsy;
    tipsy.balance = bad;
    EXPECT_THROW(ss::TrackingMpc(make, tipsy), std::invalid_argument);
    ss::MpcOptions sunk;
    sunk.height_weight = bad;
    EXPECT_THROW(ss::TrackingMpc(make, sunk), std::invalid_argument);
  }
}

}  // namespace
