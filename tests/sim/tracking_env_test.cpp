// The training environment: reward terms at their maximum on the reference itself, terminations,
// observation size, determinism, bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/start_sampler.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/sim/vector_env.hpp"

#include <algorithm>
#include <numeric>
#include <random>
#include <string>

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
    for (int t = ss::kRootOrientation; t <= ss::kJointPosition; ++t) {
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
  EXPECT_GT(steps, 5);           // not at once: it starts on the reference
  EXPECT_GT(first_reward, 4.0);  // near the 5.0 tracking maximum at the start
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

// A missed contact ends an episode per link kind: counted once its label has been on for the
// window, ended when missing for as long again; feet never by default, a window of 0 never.
TEST(TrackingEnv, AMissedContactEndsTheEpisodeAfterItsLinksWindow) {
  namespace contact = scenebot::control::contact;
  const auto run = [](contact::Link link, contact::Scene scene, const ss::EnvOptions& base) {
    ss::EnvOptions o = base;
    o.root_assist = 1.0;  // held up: nothing but the label can end it
    std::vector<std::array<std::uint8_t, 10>> labels(400);
    for (auto& l : labels) l[contact::label_index(link, scene)] = 1;
    ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), standing(400), labels, o);
    env.reset(0);
    const std::vector<float> zero(29, 0.0f);
    for (int step = 1; step < 300; ++step) {
      const ss::StepResult r = env.step(zero);
      if (r.termination == ss::Termination::kContactMismatch) return step;
      if (r.termination != ss::Termination::kNone) return -step;
    }
    return 0;
  };
  const ss::EnvOptions defaults;
  // the pelvis on a seat that is not there: 1 s to reach it, then 1 s missing (50 steps/s)
  const int pelvis = run(contact::kPelvis, contact::kTerrain, defaults);
  EXPECT_NEAR(pelvis, 100, 3);
  ss::EnvOptions hands = defaults;
  hands.hand_contact_window_s = 0.4;
  const int hand = run(contact::kLeftWrist, contact::kObject, hands);
  EXPECT_NEAR(hand, 40, 3);
  EXPECT_EQ(run(contact::kLeftFoot, contact::kObject, defaults), 0);  // feet: off by default
  ss::EnvOptions off = defaults;
  off.pelvis_contact_window_s = 0;
  EXPECT_EQ(run(contact::kPelvis, contact::kTerrain, off), 0);
}

// Also for an environment on the reference of another (training's environments share one per
// clip): the same rewards and observations, and the reference is the other's, not a copy.
TEST(TrackingEnv, SameActionsGiveTheSameRewards) {
  ss::TrackingEnv a(g1::asset_path("g1_flat.xml"), standing(100, 0.05), {});
  ss::TrackingEnv b(g1::asset_path("g1_flat.xml"), standing(100, 0.05), {});
  ss::TrackingEnv shared(g1::asset_path("g1_flat.xml"), a.reference(), {});
  EXPECT_EQ(shared.reference().get(), a.reference().get());
  EXPECT_EQ(a.reference().use_count(), 2);
  std::vector<float> action(29, 0.0f);
  for (int k = 0; k < 30; ++k) {
    action[3] = 0.2f * std::sin(0.3f * k);
    const auto ra = a.step(action), rb = b.step(action), rs = shared.step(action);
    ASSERT_EQ(ra.reward, rb.reward) << "step " << k;
    ASSERT_EQ(ra.reward, rs.reward) << "step " << k;
    ASSERT_TRUE(std::equal(a.observation().begin(), a.observation().end(), shared.observation().begin()))
        << "step " << k;
  }
  EXPECT_THROW(ss::TrackingEnv(g1::asset_path("g1_flat.xml"), std::shared_ptr<const ss::TrackingReference>{}, {}),
               std::invalid_argument);
}

// An ablated environment also builds the observation without its ablation (a DAgger teacher
// trained without it reads that one while the ablated student plays): step for step the
// observation an environment without the ablation builds.
TEST(TrackingEnv, AnAblatedEnvironmentAlsoBuildsTheUnablatedObservation) {
  ss::EnvOptions local;
  local.ablation.local = true;
  ss::TrackingEnv a(g1::asset_path("g1_flat.xml"), standing(100, 0.05), {}, local);
  ss::TrackingEnv b(g1::asset_path("g1_flat.xml"), standing(100, 0.05), {});
  ASSERT_LT(a.observation().size(), b.observation().size());
  EXPECT_EQ(b.unablated_observation().data(), b.observation().data());
  std::vector<float> action(29, 0.0f);
  for (int k = 0; k < 30; ++k) {
    action[3] = 0.2f * std::sin(0.3f * k);
    a.step(action);
    b.step(action);
    ASSERT_EQ(a.unablated_observation().size(), b.observation().size());
    ASSERT_TRUE(std::equal(b.observation().begin(), b.observation().end(), a.unablated_observation().begin()))
        << "step " << k;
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
    return std::make_unique<ss::TrackingEnv>(g1::asset_path("g1_flat.xml"), standing(120, 0.01 * i),
                                             std::vector<std::array<std::uint8_t, 10>>{}, ss::EnvOptions{});
  };
  ss::VectorEnv one(4, make, 1), two(4, make, 2);
  std::vector<float> actions(4 * 29, 0.0f);
  int resets = 0;
  for (int k = 0; k < 60; ++k) {
    for (int e = 0; e < 4; ++e) actions[static_cast<std::size_t>(e * 29 + 3)] = 0.1f * std::sin(0.2f * (k + e));
    const auto& ra = one.step(actions);
    const auto& rb = two.step(actions);
    for (int e = 0; e < 4; ++e) {
      ASSERT_EQ(ra[static_cast<std::size_t>(e)].reward, rb[static_cast<std::size_t>(e)].reward)
          << "env " << e << " step " << k;
      resets += ra[static_cast<std::size_t>(e)].termination != ss::Termination::kNone;
    }
  }
  EXPECT_GT(resets, 0);  // the training gains alone fall within 60 steps: episodes ended and restarted
  EXPECT_THROW(one.step(std::vector<float>(29, 0.0f)), std::invalid_argument);
}

TEST(StartSampler, StartsWhereThePolicyFails) {
  ss::StartSampler sampler(1000, 7);                                     // 20 bins of 50 frames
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
  EXPECT_GT(p[14], 0.3);              // the failing bin dominates
  EXPECT_GT(p[13], p[12]);            // bins just before a failure share its blame
  EXPECT_NEAR(p[2], 0.1 / 20, 1e-9);  // the rest keep the uniform floor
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
  options.pushes.enabled = true;
  options.pushes.interval_s = {0.2, 0.4};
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

namespace {

// `m` moved rigidly: turned by `yaw` about z at the origin, then shifted by `shift`.
RobotMotion moved(RobotMotion m, double yaw, const Eigen::Vector3d& shift) {
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  for (std::size_t f = 0; f < m.root_pos_w.size(); ++f) {
    m.root_pos_w[f] = turn * m.root_pos_w[f] + shift;
    m.root_quat_w[f] = turn * m.root_quat_w[f];
  }
  return m;
}

}  // namespace

// Bodies are scored in the world frame against the reference moved to the robot's anchor in x, y
// and yaw (BeyondMimic's rule): a pose that is only displaced and turned keeps the body terms at
// their maximum (the root terms pay for it), a pose that leans or sinks loses them. In the pelvis
// frame (the old rule) leaning and sinking cost nothing: both assertions below fail there.
TEST(TrackingEnv, BodyRewardsSeeLeaningAndSinkingButNotADisplacedRobot) {
  const RobotMotion ref = standing(60);
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), ref, {});
  const auto body = [](const ss::StepResult& r) { return r.terms[ss::kBodyPosition]; };
  const auto ori = [](const ss::StepResult& r) { return r.terms[ss::kBodyOrientation]; };

  const ss::StepResult shifted = env.score_pose(30, moved(ref, 0.7, {0.5, -0.3, 0.0}), 30);
  EXPECT_NEAR(body(shifted), 1.0, 1e-9);
  EXPECT_NEAR(ori(shifted), 1.0, 1e-9);
  EXPECT_LT(shifted.terms[ss::kRootPosition], 0.5 * 0.1);  // 0.58 m off: the root term pays

  RobotMotion leaning = ref;  // 0.3 rad forward about the pelvis
  for (auto& q : leaning.root_quat_w) q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())) * q;
  const ss::StepResult leaned = env.score_pose(30, leaning, 30);
  std::printf("lean 0.3 rad: body position %.3f, body orientation %.3f (max 1.0)\n", body(leaned), ori(leaned));
  EXPECT_LT(body(leaned), 0.9);  // 0.870 (the pelvis frame: 1.0)
  EXPECT_LT(ori(leaned), 0.7);

  RobotMotion sunk = ref;
  for (auto& p : sunk.root_pos_w) p.z() -= 0.15;
  const ss::StepResult low = env.score_pose(30, sunk, 30);
  EXPECT_NEAR(body(low), std::exp(-0.15 * 0.15 / (0.3 * 0.3)), 1e-6);  // every body 15 cm low
}

// A fall names the rule that ended it (the first that held, in this order): root height, tilt,
// then the ankles and wrists, each 0.25 m of height off the reference's.
TEST(TrackingEnv, AFallNamesItsRule) {
  const RobotMotion ref = standing(60);
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), ref, {});
  EXPECT_TRUE(env.score_pose(30, ref, 30).fall_rule.empty());
  RobotMotion sunk = ref;
  for (auto& p : sunk.root_pos_w) p.z() -= 0.3;
  EXPECT_EQ(env.score_pose(30, sunk, 30).fall_rule, "root height");
  RobotMotion leaning = ref;  // 1 rad forward about the pelvis: projected gravity 0.96 off
  for (auto& q : leaning.root_quat_w) q = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY())) * q;
  const ss::StepResult leaned = env.score_pose(30, leaning, 30);
  EXPECT_EQ(leaned.termination, ss::Termination::kFall);
  EXPECT_EQ(leaned.fall_rule, "tilt");
  RobotMotion knee_up = ref;  // the right foot lifted about 0.3 m, the pelvis where it was
  for (auto& q : knee_up.joint_pos) {
    q[6] = -1.5;  // right hip pitch
    q[9] = 2.0;   // right knee
  }
  const ss::StepResult lifted = env.score_pose(30, knee_up, 30);
  EXPECT_EQ(lifted.termination, ss::Termination::kFall);
  EXPECT_EQ(lifted.fall_rule, "right ankle height");
}

// Both arms twisted far off (shoulder yaw and wrist roll, as a walking policy held them 1-2 rad
// off): the body-orientation kernel (sigma 0.4 rad) has saturated there, flat, so a first step
// back gains nothing from it; the wide joint-position kernel (sigma 1 rad) pays for that step.
TEST(TrackingEnv, ArmsFarOffTheReferenceAreStillPulledBackByTheJointTerm) {
  const RobotMotion ref = standing(60);
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), ref, {});
  const auto twisted = [&](double rad) {
    RobotMotion m = ref;
    for (auto& q : m.joint_pos) {
      for (int j : {17, 24}) q[j] += rad;        // shoulder yaw
      for (int j : {19, 26}) q[j] -= 1.2 * rad;  // wrist roll
    }
    return m;
  };
  const ss::StepResult far = env.score_pose(30, twisted(1.5), 30), half = env.score_pose(30, twisted(0.75), 30);
  const ss::StepResult step_back = env.score_pose(30, twisted(1.4), 30);
  std::printf(
      "arms twisted 1.5 / 0.75 rad: body orientation %.3f / %.3f (max 1), joint position %.3f / %.3f (max 0.5)\n",
      far.terms[ss::kBodyOrientation], half.terms[ss::kBodyOrientation], far.terms[ss::kJointPosition],
      half.terms[ss::kJointPosition]);
  const auto joint_term = [](double rad) {  // closed form: exp(-mean squared joint error / 1 rad^2)
    return 0.5 * std::exp(-2 * (rad * rad + 1.44 * rad * rad) / 29.0);
  };
  EXPECT_NEAR(far.terms[ss::kJointPosition], joint_term(1.5), 1e-6);
  EXPECT_NEAR(half.terms[ss::kJointPosition], joint_term(0.75), 1e-6);
  EXPECT_LT(far.terms[ss::kBodyOrientation], 0.01);
  const double body_gain = step_back.terms[ss::kBodyOrientation] - far.terms[ss::kBodyOrientation];
  const double joint_gain = step_back.terms[ss::kJointPosition] - far.terms[ss::kJointPosition];
  std::printf("0.1 rad back: body orientation +%.4f, joint position +%.4f\n", body_gain, joint_gain);
  EXPECT_GT(joint_gain, 5 * body_gain);
}

// The invariance a user relies on: the same clip moved 3 m and turned 90 degrees plays the same.
// Under the training gains alone (a zero default-offset action) the robot falls within about a
// second; it falls at the same step, with the same rewards, wherever the clip is.
TEST(TrackingEnv, AClipMovedAndTurnedPlaysTheSame) {
  const RobotMotion ref = standing(200, 0.05);
  ss::TrackingEnv here(g1::asset_path("g1_flat.xml"), ref, {});
  ss::TrackingEnv there(g1::asset_path("g1_flat.xml"), moved(ref, M_PI / 2, {3.0, 0.0, 0.0}), {});
  here.reset(0);
  there.reset(0);
  const std::vector<float> zero(29, 0.0f);
  int fell_here = -1, fell_there = -1;
  double reward_gap = 0;
  for (int k = 0; k < 199 && (fell_here < 0 || fell_there < 0); ++k) {
    const ss::StepResult a = fell_here < 0 ? here.step(zero) : ss::StepResult{};
    const ss::StepResult b = fell_there < 0 ? there.step(zero) : ss::StepResult{};
    if (fell_here < 0 && fell_there < 0) reward_gap = std::max(reward_gap, std::abs(a.reward - b.reward));
    if (fell_here < 0 && a.termination != ss::Termination::kNone) fell_here = k;
    if (fell_there < 0 && b.termination != ss::Termination::kNone) fell_there = k;
  }
  std::printf("fell at step %d here, %d moved and turned; largest reward gap %.2e\n", fell_here, fell_there,
              reward_gap);
  ASSERT_GT(fell_here, 0);
  EXPECT_LE(std::abs(fell_here - fell_there), std::max(1, fell_here / 20));  // within 5 %
  EXPECT_LT(reward_gap, 0.02);
}

// Start noise: BeyondMimic's ranges, per episode, from the seed; off: exactly the reference.
TEST(TrackingEnv, StartNoiseStaysInItsRangesAndFollowsTheSeed) {
  const RobotMotion ref = standing(100);
  ss::EnvOptions options;
  options.start_noise.enabled = true;
  options.randomization.seed = 5;
  ss::TrackingEnv env(g1::asset_path("g1_flat.xml"), ref, {}, options);
  ss::TrackingEnv twin(g1::asset_path("g1_flat.xml"), ref, {}, options);
  double max_dx = 0, max_joint = 0;
  for (int episode = 0; episode < 20; ++episode) {
    env.reset(40);
    twin.reset(40);
    const mjData* d = env.robot().data();
    const mjModel* m = env.robot().model();
    ASSERT_EQ(d->qpos[0], twin.robot().data()->qpos[0]);
    max_dx = std::max(max_dx, std::abs(d->qpos[0] - ref.root_pos_w[40].x()));
    EXPECT_LE(std::abs(d->qpos[2] - ref.root_pos_w[40].z()), 0.01 + 1e-9);
    EXPECT_LE(std::abs(d->qvel[0]), 0.5 + 1e-9);
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const double dq = std::abs(d->qpos[m->jnt_qposadr[j + 1]] - ref.joint_pos[40][static_cast<Eigen::Index>(j)]);
      EXPECT_LE(dq, 0.1 + 1e-9) << "joint " << j;
      max_joint = std::max(max_joint, dq);
    }
  }
  EXPECT_GT(max_dx, 0.02);  // the noise is there
  EXPECT_GT(max_joint, 0.05);
  ss::TrackingEnv quiet(g1::asset_path("g1_flat.xml"), ref, {});
  quiet.reset(40);
  EXPECT_EQ(quiet.robot().data()->qpos[0], ref.root_pos_w[40].x());
}

#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

// The left/right mirror of a motion is a motion of the same robot: by forward kinematics every
// body of the mirror is its partner's position reflected through the x-z plane (our G1 is
// symmetric), and mirroring twice gives the motion back.
TEST(Mirror, EveryBodyIsItsPartnersReflection) {
  RobotMotion m = standing(30);
  std::mt19937 rng(3);
  for (std::size_t f = 0; f < m.joint_pos.size(); ++f) {
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {  // an asymmetric pose, inside every range
      std::uniform_real_distribution<double> in(0.8 * g1::kJoints[j].lower_rad, 0.8 * g1::kJoints[j].upper_rad);
      m.joint_pos[f][static_cast<Eigen::Index>(j)] = in(rng);
    }
    m.root_pos_w[f] = {0.3 * f / 30.0, 0.2, 0.8};
    m.root_quat_w[f] = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                                          Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  }
  const RobotMotion mirrored = scenebot::motion::mirror(m);
  const auto model = ss::load_model(g1::asset_path("g1.xml"));
  const auto a = ss::forward_kinematics(model.get(), m);
  const auto b = ss::forward_kinematics(model.get(), mirrored);
  double worst = 0;
  int pairs = 0;
  for (std::size_t i = 0; i < a.body_names.size(); ++i) {
    std::string partner = a.body_names[i];
    if (partner.rfind("left_", 0) == 0)
      partner = "right_" + partner.substr(5);
    else if (partner.rfind("right_", 0) == 0)
      partner = "left_" + partner.substr(6);
    const auto k =
        static_cast<std::size_t>(std::find(b.body_names.begin(), b.body_names.end(), partner) - b.body_names.begin());
    ASSERT_LT(k, b.body_names.size()) << partner;
    for (std::size_t f = 0; f < m.joint_pos.size(); ++f) {
      const Eigen::Vector3d p = a.pos_w[f][i];
      worst = std::max(worst, (b.pos_w[f][k] - Eigen::Vector3d(p.x(), -p.y(), p.z())).norm());
    }
    ++pairs;
  }
  std::printf("%d bodies, worst mirror mismatch %.2e m\n", pairs, worst);
  EXPECT_GT(pairs, 25);
  EXPECT_LT(worst, 1e-4);
  const RobotMotion twice = scenebot::motion::mirror(mirrored);
  for (std::size_t f = 0; f < m.joint_pos.size(); ++f) {
    EXPECT_LT((twice.joint_pos[f] - m.joint_pos[f]).norm(), 1e-12);
    EXPECT_LT(twice.root_quat_w[f].angularDistance(m.root_quat_w[f]), 1e-12);
  }
}
