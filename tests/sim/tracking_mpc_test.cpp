// The sampling MPC over the training environment: a rollout copy steps exactly as its plant, the
// planner keeps the G1 up longer than PD on the reference alone, and its actions follow the seed
// whatever the thread count.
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
    for (std::size_t i = 0; i < plant.observation().size(); ++i) ASSERT_EQ(plant.observation()[i], copy.observation()[i]) << "step " << k << ", input " << i;
  }
  EXPECT_EQ(plant.pushes(), copy.pushes());
  EXPECT_GT(plant.pushes(), 1);

  ss::TrackingEnv shorter(g1::asset_path("g1_flat.xml"), standing(150), {}, o);
  EXPECT_THROW(shorter.copy_state_from(plant), std::invalid_argument);
}

// Not yet: up to the clip's end. Measured here: PD alone falls after 43 steps, the MPC at 16 x 0.3 s
// after 56 (32 x 0.5 s with noise 0.4 on deploy/motions/stand.csv: 1.10 of 2.96 s). The test holds
// what is true today (it plans better than its own zero plan, every replan counted); raise it to the
// clip's end when the planner balances the G1.
TEST(TrackingMpc, StaysUpLongerThanPdOnTheReference) {
  const RobotMotion reference = standing(150);  // 3 s
  ss::TrackingEnv pd(g1::asset_path("g1_flat.xml"), reference, {}, mpc_env());
  pd.reset(0);
  const std::vector<float> zero(29, 0.0f);
  int pd_steps = 0;
  for (ss::Termination t = ss::Termination::kNone; t == ss::Termination::kNone;) {
    t = pd.step(zero).termination;
    ++pd_steps;
  }

  // predictive sampling (the best plan), then MPPI (the return-weighted mean of the plans)
  for (const double temperature : {0.0, 1.0}) {
    ss::MpcOptions mo;
    mo.rollouts = 16;
    mo.horizon_s = 0.3;
    mo.knots = 3;
    mo.noise = 0.2;
    mo.temperature = temperature;
    ss::TrackingMpc mpc([&] { return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env()); },
                        mo);
    ss::TrackingEnv plant(g1::asset_path("g1_flat.xml"), reference, {}, mpc_env());
    plant.reset(0);
    std::vector<float> action(29);
    int steps = 0;
    ss::Termination end = ss::Termination::kNone;
    double min_height = 1e9;
    while (end == ss::Termination::kNone) {
      mpc.plan(plant, action);
      end = plant.step(action).termination;
      min_height = std::min(min_height, plant.robot().data()->qpos[2]);
      ++steps;
    }
    const auto& s = mpc.stats();
    std::printf("PD on the reference falls after %d steps; the MPC (16 x 0.3 s, temperature %.1f) reaches step %d (%s), pelvis at "
                "least %.3f m; best plans: shifted %ld, zero %ld, noisy %ld\n",
                pd_steps, temperature, steps, std::string(ss::termination_name(end)).c_str(), min_height, s.best_counts[0],
                s.best_counts[1], s.best_counts[2]);
    EXPECT_LT(pd_steps, 149);
    EXPECT_GT(steps, pd_steps + 5) << "temperature " << temperature;
    EXPECT_EQ(s.replans, steps);
    EXPECT_EQ(s.best_counts[0] + s.best_counts[1] + s.best_counts[2], steps);
    EXPECT_GT(s.best_counts[2], 0);  // noise found better plans than the nominal at least once
    EXPECT_GT(s.rollout_steps, static_cast<long>(steps) * 16);  // every candidate simulated more than one step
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
    ss::TrackingMpc mpc([&] { return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env()); },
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

TEST(TrackingMpc, OptionsOutOfRangeAreRefused) {
  const RobotMotion reference = standing(20);
  const auto make = [&] { return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), reference, Labels{}, mpc_env()); };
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
}

}  // namespace
