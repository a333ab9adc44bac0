// The evaluation (issue #8): the generated sitting clip and its reconstructed seat, the suite file
// and its errors, the success rules, the tables and the radar plot; and `scenebot eval` /
// `scenebot render` as a user runs them, with the committed standing policy; what a run with an
// object counts as kept.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "scenebot/core/config.hpp"
#include "scenebot/core/data.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/rl/eval.hpp"
#include "scenebot/rl/play.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/reference_check.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/tracking_mpc.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace rl = scenebot::rl;
using scenebot::testing::Process;

namespace {

fs::path temp_dir() {
  char tmpl[] = "/tmp/scenebot_eval_XXXXXX";
  return fs::path(mkdtemp(tmpl));
}

std::string scenebot_exe() { return scenebot::testing::bin_dir() + "/../scenebot"; }
std::string stand_policy() { return std::string(SCENEBOT_SOURCE_DIR) + "/trainer/policies/stand/policy.safetensors"; }
std::string stand_clip() { return std::string(SCENEBOT_SOURCE_DIR) + "/deploy/motions/stand.csv"; }

std::string write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

// A suite of the committed standing clip (free, 3 s) and a generated seat (sit, 7 s).
std::string tiny_suite(const fs::path& dir) {
  return write(dir / "suite.yaml",
               "env: {fall_height_error_m: 0.25}\nsequences:\n"
               "  - {category: free, name: stand, motion: " +
                   stand_clip() +
                   ", fps: 30}\n"
                   "  - {category: sit, name: sit, generate: sit, seat_height_m: 0.36}\n");
}

// The tiny suite prepared in a fresh folder, and the committed standing policy.
struct TinyEval {
  fs::path dir = temp_dir();
  rl::EvalSuite suite = rl::load_eval_suite(tiny_suite(dir));
  std::vector<rl::EvalClip> clips = rl::prepare_suite(suite, (dir / "work").string());
  scenebot::control::Policy policy = scenebot::control::Policy::load(stand_policy());
};

}  // namespace

TEST(Eval, GeneratedSitIsFeasibleAndReachesTheSeat) {
  const auto m = rl::generate_sit_motion(0.36);
  ASSERT_EQ(m.num_frames(), 351);  // 7 s at 50 Hz
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  mjData* d = mj_makeData(model.get());
  const int left = mj_name2id(model.get(), mjOBJ_SITE, "left_foot_site");
  double max_foot_motion = 0, lowest_pelvis = 10;
  Eigen::Vector3d first_foot;
  for (int f = 0; f < m.num_frames(); ++f) {
    scenebot::sim::set_qpos(model.get(), d, m, f);
    mj_kinematics(model.get(), d);
    const Eigen::Vector3d foot(d->site_xpos + 3 * left);
    if (f == 0) first_foot = foot;
    max_foot_motion = std::max(max_foot_motion, (foot - first_foot).norm());
    lowest_pelvis = std::min(lowest_pelvis, m.root_pos_w[f].z());
  }
  mj_deleteData(d);
  std::printf("foot moved at most %.2f mm; lowest pelvis %.3f m\n", 1000 * max_foot_motion, lowest_pelvis);
  EXPECT_NEAR(max_foot_motion, 0.10, 1e-3);  // seated, the feet slide 10 cm forward and back
  EXPECT_NEAR(first_foot.z(), 0.0, 1e-6);    // soles on the floor
  EXPECT_NEAR(lowest_pelvis - 0.10, 0.36, 0.01);
  EXPECT_NEAR(m.root_pos_w.front().z(), m.root_pos_w.back().z(), 1e-9);  // stands up again

  // the reconstruction finds the seat under the pelvis, and labels the pelvis on it while seated
  const auto r = scenebot::scene::reconstruct(model.get(), m);
  int seats = 0;
  double seat_top = 0;
  for (const auto& b : r.terrain) {
    if (b.seat) ++seats, seat_top = b.top_m;
  }
  int pelvis_frames = 0;
  for (const auto& l : r.labels) pelvis_frames += l[8];
  std::printf("%zu terrain box(es), %d seat(s) (top %.3f m), pelvis labelled on %d frames\n", r.terrain.size(), seats,
              seat_top, pelvis_frames);
  EXPECT_EQ(seats, 1);
  EXPECT_NEAR(seat_top, 0.36, 0.05);
  EXPECT_GT(pelvis_frames, 50);   // the 2 s seated phase is 100 frames
  EXPECT_LT(pelvis_frames, 250);  // not while standing
  // a body can follow it on that seat (the old upright-trunk sit had its centre of mass 0.12-0.21 m
  // behind the sole centre for 40 % of the way down): scene/reference_check.hpp
  const auto check = scenebot::scene::check_reference(model.get(), m, r.labels, scenebot::scene::scene_geometry(r));
  EXPECT_TRUE(check.feasible()) << check.summary();
  EXPECT_EQ(check.frames_outside, 0) << check.summary();
  for (const double h : {0.30, 0.45}) {  // the seat heights the issue asks for
    const auto mh = rl::generate_sit_motion(h);
    const auto rh = scenebot::scene::reconstruct(model.get(), mh);
    const auto ch = scenebot::scene::check_reference(model.get(), mh, rh.labels, scenebot::scene::scene_geometry(rh));
    EXPECT_EQ(ch.frames_outside, 0) << h << " m: " << ch.summary();
    EXPECT_TRUE(ch.feasible()) << h << " m: " << ch.summary();
    ASSERT_EQ(rh.terrain.size(), 1u) << h << " m";
    EXPECT_NEAR(rh.terrain[0].top_m, h, 0.01) << h << " m";
  }
  EXPECT_THROW(rl::generate_sit_motion(0.9), std::invalid_argument);
}

TEST(Eval, SuiteErrorsNameTheFileLineAndField) {
  const fs::path dir = temp_dir();
  auto error_of = [&](const std::string& yaml) {
    const std::string path = write(dir / "bad.yaml", yaml);
    try {
      rl::load_eval_suite(path);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string clip = stand_clip();
  std::string e = error_of("sequences:\n  - {category: swim, motion: " + clip + "}\n");
  EXPECT_NE(e.find("bad.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("sequences[0].category"), std::string::npos) << e;
  e = error_of("sequences:\n  - {category: free, motion: " + clip + "}\n  - {category: free, motion: nowhere.csv}\n");
  EXPECT_NE(e.find("bad.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
  e = error_of("sequences:\n  - {category: sit, generate: sit, seat_height_m: 1.5}\n");
  EXPECT_NE(e.find("sequences[0].seat_height_m"), std::string::npos) << e;
  e = error_of("sequences:\n  - {motion: " + clip + "}\n");
  EXPECT_NE(e.find("category': missing"), std::string::npos) << e;
  e = error_of("sequence: []\n");
  EXPECT_NE(e.find("unknown field 'sequence'"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(Eval, SuccessRulesPerCategory) {
  rl::PlayResult ok;
  ok.ended_by = "clip end";
  EXPECT_TRUE(rl::success(rl::Category::kFree, ok));
  rl::PlayResult fell = ok;
  fell.fell = true;
  for (int c = 0; c < rl::kNumCategories; ++c) EXPECT_FALSE(rl::success(static_cast<rl::Category>(c), fell));
  rl::PlayResult high = ok;
  high.max_root_height_error_m = 0.21;
  EXPECT_FALSE(rl::success(rl::Category::kTerrain, high));
  high.max_root_height_error_m = 0.19;
  EXPECT_TRUE(rl::success(rl::Category::kTerrain, high));
  EXPECT_FALSE(rl::success(rl::Category::kObject, ok));  // never released by the magic force
  ok.object_held = true;
  EXPECT_TRUE(rl::success(rl::Category::kObject, ok));
  EXPECT_FALSE(rl::success(rl::Category::kSit, ok));
  ok.seat_touched = true;
  EXPECT_TRUE(rl::success(rl::Category::kSit, ok));
}

// The standing policy on the tiny suite, in-process: it stands (free: success, centimetre errors)
// and does not sit (sit: failure). The table, CSV and radar plot carry those numbers.
TEST(Eval, StandingPolicyStandsButDoesNotSit) {
  const TinyEval t;
  const auto& [dir, suite, clips, policy] = t;
  ASSERT_EQ(clips.size(), 2u);
  EXPECT_TRUE(fs::is_regular_file(dir / "work/scenes/sit/scene.xml"));
  const rl::MethodResult m = rl::evaluate("stand", policy, clips, suite.env);
  ASSERT_EQ(m.sequences.size(), 2u);
  const auto& free = m.sequences[0];
  const auto& sit = m.sequences[1];
  std::printf("free: %s %.2f s, E_root %.3f m, E_joint %.3f; sit: %s (%s), pelvis on the seat %d, E_root %.3f m\n",
              free.success ? "success" : "failure", free.play.survived_s, free.play.root_error_m,
              free.play.joint_error_rad, sit.success ? "success" : "failure", sit.play.ended_by.c_str(),
              sit.play.seat_touched, sit.play.root_error_m);
  EXPECT_TRUE(free.success);
  EXPECT_LT(free.play.root_error_m, 0.05);
  EXPECT_LT(free.play.joint_error_rad, 0.1);
  EXPECT_TRUE(sit.play.wants_seat);
  EXPECT_FALSE(sit.success);
  EXPECT_FALSE(sit.play.seat_touched);
  const auto& cell = m.cells[static_cast<std::size_t>(rl::Category::kFree)];
  EXPECT_EQ(cell.sequences, 1);
  EXPECT_EQ(cell.successes, 1);
  EXPECT_DOUBLE_EQ(cell.root_position_error_m, free.play.root_error_m);

  const std::string md = rl::table_markdown({m});
  EXPECT_NE(md.find("| paper, Table 3 (Ours) | 100 % | 0.089 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| stand | 100 % (1/1) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| - | - | - | - | - | - | - | - | 0 % (0/1) |"), std::string::npos)
      << md;  // terrain, object empty
  const std::string csv = rl::table_csv({m});
  EXPECT_NE(csv.find("category,stand,free,,1,1.0000,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("sequence,stand,sit,sit,1,0,"), std::string::npos) << csv;
  rl::MethodResult zeroed = m;  // a method name with a comma is quoted, not split
  zeroed.method = "stand, labels \"zeroed\"";
  EXPECT_NE(rl::table_csv({zeroed}).find("category,\"stand, labels \"\"zeroed\"\"\",free,,1,"), std::string::npos)
      << rl::table_csv({zeroed});
  // the radar plot has the method's colour on it (only free and sit axes: 6 axes)
  const auto img = rl::radar_plot({m}, "test");
  int coloured = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) coloured += img.get(x, y) == scenebot::core::palette(0);
  }
  EXPECT_GT(coloured, 500);
  fs::remove_all(dir);
}

// Robustness trials (`scenebot eval --trials`): a perturbed start is the training's start noise,
// scaled and seeded (the same seed plays the same run, another seed another, scale 0 the
// deterministic run); evaluate() counts the trials beside the deterministic run, whose figures do
// not change, and the tables show their rate.
TEST(Eval, TrialsStartFromSeededPerturbationsBesideTheDeterministicRun) {
  const TinyEval t;
  const auto& [dir, suite, clips, policy] = t;
  ASSERT_EQ(clips.size(), 2u);
  const rl::Clip& stand = clips[0].clip;
  const rl::PlayResult plain = rl::play(stand, policy, suite.env);
  const rl::PlayResult zero = rl::play(stand, policy, suite.env, 0, {}, {0.0, 7});
  const rl::PlayResult a = rl::play(stand, policy, suite.env, 0, {}, {0.5, 7});
  const rl::PlayResult again = rl::play(stand, policy, suite.env, 0, {}, {0.5, 7});
  const rl::PlayResult b = rl::play(stand, policy, suite.env, 0, {}, {0.5, 8});
  std::printf("root error: deterministic %.4f m, seed 7 %.4f m (first step %.4f), seed 8 %.4f m\n", plain.root_error_m,
              a.root_error_m, a.root_error_per_step_m.front(), b.root_error_m);
  EXPECT_EQ(zero.root_error_m, plain.root_error_m);
  EXPECT_EQ(again.root_error_m, a.root_error_m);
  EXPECT_EQ(again.survived_s, a.survived_s);
  EXPECT_GT(std::abs(a.root_error_m - plain.root_error_m), 1e-4);
  EXPECT_GT(std::abs(a.root_error_m - b.root_error_m), 1e-4);
  EXPECT_GT(a.root_error_per_step_m.front(), plain.root_error_per_step_m.front() + 1e-3) << "the start is moved";
  EXPECT_THROW(rl::play(stand, policy, suite.env, 0, {}, {-1.0, 1}), std::invalid_argument);

  const rl::MethodResult m = rl::evaluate("stand", policy, clips, suite.env, {}, {.count = 3, .start_noise = 0.5});
  ASSERT_EQ(m.sequences.size(), 2u);
  const auto& free = m.sequences[0];
  const auto& sit = m.sequences[1];
  std::printf("trials: free %d of %d, sit %d of %d\n", free.trial_successes, free.trials, sit.trial_successes,
              sit.trials);
  EXPECT_EQ(free.play.root_error_m, plain.root_error_m) << "the deterministic run is the same";
  EXPECT_TRUE(free.success);
  EXPECT_EQ(free.trials, 3);
  EXPECT_EQ(free.trial_successes, 3) << "the standing policy stands from half the training's start noise";
  EXPECT_EQ(sit.trials, 3);
  EXPECT_EQ(sit.trial_successes, 0) << "and never sits";
  const auto& cell = m.cells[static_cast<std::size_t>(rl::Category::kFree)];
  EXPECT_EQ(cell.sequences, 1);
  EXPECT_EQ(cell.trials, 3);
  EXPECT_DOUBLE_EQ(cell.trial_success_rate(), 1.0);
  const std::string md = rl::table_markdown({m});
  EXPECT_NE(md.find("| stand | 100 % (1/1), 100 % (3/3) perturbed |"), std::string::npos) << md;
  const std::string csv = rl::table_csv({m});
  EXPECT_NE(csv.find("category,stand,free,,1,1.0000,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",,,,3,1.0000\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",clip end,3,1.0000\n"), std::string::npos) << csv;
  // without trials the two columns are empty
  EXPECT_NE(rl::table_csv({rl::evaluate("plain", policy, {clips[0]}, suite.env)}).find(",clip end,,\n"),
            std::string::npos);

  Process refused({scenebot_exe(), "eval", "--suite", tiny_suite(dir), "--mpc", "--trials", "2"});
  EXPECT_NE(refused.wait(60s), 0);
  EXPECT_NE(refused.output().find("--trials plays the policy in-process"), std::string::npos) << refused.output();
  fs::remove_all(dir);
}

// A policy plays with its own file's ablation switches, as it plays on its own layout version: the
// standing policy's networks in a file marked no-label play the labelled sit exactly as the
// standing policy does with the labels zeroed at test time, not as it does seeing them (from the
// seated frame, where the pelvis label is on).
TEST(Eval, APolicyPlaysWithItsOwnAblationSwitches) {
  namespace sc = scenebot::control;
  const fs::path dir = temp_dir();
  const rl::EvalSuite suite = rl::load_eval_suite(tiny_suite(dir));
  const auto clips = rl::prepare_suite(suite, (dir / "work").string());
  const rl::Clip& sit = clips.at(1).clip;
  const auto stand = sc::Policy::load(stand_policy());
  const sc::Policy marked(sc::Ablation{.no_labels = true}, stand.mean(), stand.stddev(), stand.actor(), stand.log_std(),
                          stand.action_rule(), stand.layout().version());
  rl::EnvConfig zeroed = suite.env;
  zeroed.ablation.no_labels = true;
  const int seated = 175;  // 3.5 s: the pelvis on the seat, its label on
  const rl::PlayResult own = rl::play(sit, marked, suite.env, seated);
  const rl::PlayResult blind = rl::play(sit, stand, zeroed, seated);
  const rl::PlayResult seeing = rl::play(sit, stand, suite.env, seated);
  std::printf("sit: marked no-label %.2f s, E_root %.5f m; labels zeroed %.2f s, %.5f m; seen %.2f s, %.5f m\n",
              own.survived_s, own.root_error_m, blind.survived_s, blind.root_error_m, seeing.survived_s,
              seeing.root_error_m);
  EXPECT_EQ(own.survived_s, blind.survived_s);
  EXPECT_EQ(own.root_error_m, blind.root_error_m);
  EXPECT_EQ(own.joint_error_rad, blind.joint_error_rad);
  EXPECT_NE(seeing.root_error_m, blind.root_error_m);
  fs::remove_all(dir);
}

// The trace of a run (rl::LinkTrace, `scenebot play --trace`): the standing policy through the
// generated sit with the fall rules off (it topples onto the seat): a row per step, the reference's
// pelvis the clip's root, the robot's the run's pelvis height, the labels and contacts giving the
// run's own contact accuracy; on the standing clip both feet down; the CSV a line per step with
// every column.
TEST(Eval, ATraceHoldsEveryStepOfTheRun) {
  namespace contact = scenebot::control::contact;
  const TinyEval t;
  const auto& [dir, suite, clips, policy] = t;
  ASSERT_EQ(clips.size(), 2u);
  const rl::Clip& sit = clips[1].clip;
  rl::LinkTrace trace;
  const auto r = rl::play(sit, policy, rl::EnvConfig{.fall_height_error_m = 10, .fall_tilt = 10}, 0, trace.observer());
  const auto& rows = trace.rows();
  ASSERT_EQ(rows.size(), r.time_s.size());
  const auto pelvis = static_cast<std::size_t>(contact::kPelvis);
  const std::size_t seat = contact::label_index(contact::kPelvis, contact::kTerrain);
  long labelled = 0, matched = 0;
  int seat_labelled = 0, seat_touched = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& row = rows[i];
    ASSERT_NEAR(row.time_s, r.time_s[i], 1e-9) << "step " << i;
    ASSERT_EQ(row.frame, static_cast<int>(i) + 1);
    ASSERT_NEAR(row.reference_w[pelvis][2], sit.motion.root_pos_w[static_cast<std::size_t>(row.frame)].z(), 1e-6);
    ASSERT_NEAR(row.robot_w[pelvis][2], r.pelvis_height_m[i], 1e-9);
    for (std::size_t l = 0; l < scenebot::control::kNumLabels; ++l) {
      labelled += row.labels[l];
      matched += row.labels[l] && row.contacts[l];
    }
    seat_labelled += row.labels[seat];
    seat_touched += row.labels[seat] && row.contacts[seat];
  }
  std::printf(
      "sit: %zu steps (%s), contacts %ld of %ld labelled (the run's accuracy %.4f), the seat labelled %d, "
      "touched then %d\n",
      rows.size(), r.ended_by.c_str(), matched, labelled, r.contact_accuracy, seat_labelled, seat_touched);
  EXPECT_GT(seat_labelled, 50);
  EXPECT_NEAR(static_cast<double>(matched) / static_cast<double>(labelled), r.contact_accuracy, 1e-12);
  EXPECT_EQ(seat_touched > 0, r.seat_touched);

  rl::LinkTrace standing;
  const auto s = rl::play(clips[0].clip, policy, suite.env, 0, standing.observer());
  int both_feet = 0, labels = 0;
  for (const auto& row : standing.rows()) {
    both_feet += row.contacts[contact::label_index(contact::kLeftFoot, contact::kTerrain)] &&
                 row.contacts[contact::label_index(contact::kRightFoot, contact::kTerrain)];
    for (auto v : row.labels) labels += v;
  }
  std::printf("stand: %zu steps (%s), both feet down at %d, labels %d\n", standing.rows().size(), s.ended_by.c_str(),
              both_feet, labels);
  EXPECT_EQ(s.ended_by, "clip end");
  EXPECT_GT(both_feet, static_cast<int>(standing.rows().size()) * 9 / 10);
  EXPECT_EQ(labels, 0);

  const std::string csv = (dir / "trace.csv").string();
  trace.write_csv(csv);
  std::ifstream in(csv);
  std::string line;
  std::size_t lines = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 61) << "line " << lines;  // 2 + 5 x 6 + 10 x 3 columns
    if (lines == 0) {
      EXPECT_EQ(line.rfind("time_s,frame,left_wrist_x_m,", 0), 0u) << line;
    }
    ++lines;
  }
  EXPECT_EQ(lines, rows.size() + 1);
  EXPECT_THROW(trace.write_csv((dir / "missing" / "trace.csv").string()), std::runtime_error);
  fs::remove_all(dir);
}

// An expert's demonstration (rl::record_mpc_demonstration, `scenebot mpc --demos`): the standing
// clip under a small MPC with noise of std 0.1 on the executed actions: a step per policy step, the
// noise measured back from executed - expert, the last step the clip's end; led by a policy for
// its first 0.2 s, only the MPC's steps after it are recorded; the npz reads back as written, and a
// file that is not one is refused by name.
TEST(Eval, AnMpcDemonstrationRoundTripsItsNpz) {
  const fs::path dir = temp_dir();
  const auto clips = rl::prepare_suite(rl::load_eval_suite(tiny_suite(dir)), (dir / "work").string());
  const rl::Clip& stand = clips[0].clip;
  scenebot::sim::MpcOptions mpc;
  mpc.rollouts = 4;
  mpc.horizon_s = 0.2;
  rl::Demonstration d;
  const auto r = rl::record_mpc_demonstration(stand, mpc, rl::EnvConfig{}, 0.1, 5, d);
  ASSERT_EQ(d.steps(), r.time_s.size());
  ASSERT_EQ(d.obs.size(), d.steps() * static_cast<std::size_t>(d.obs_dim));
  ASSERT_EQ(d.priv.size(), d.steps() * static_cast<std::size_t>(d.priv_dim));
  ASSERT_EQ(d.expert.size(), d.steps() * scenebot::robot::g1::kNumJoints);
  ASSERT_EQ(d.executed.size(), d.expert.size());
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < d.expert.size(); ++i) {
    const double n = d.executed[i] - d.expert[i];
    sum += n;
    sum2 += n * n;
  }
  const double count = static_cast<double>(d.expert.size());
  const double std = std::sqrt(sum2 / count - (sum / count) * (sum / count));
  std::printf("%zu steps (%s), obs %d, priv %d, noise mean %.4f std %.4f\n", d.steps(), r.ended_by.c_str(), d.obs_dim,
              d.priv_dim, sum / count, std);
  EXPECT_EQ(r.ended_by, "clip end");
  EXPECT_NEAR(std, 0.1, 0.005);
  EXPECT_NEAR(sum / count, 0.0, 0.01);
  EXPECT_EQ(d.dones.back(), 2);
  EXPECT_EQ(std::count(d.dones.begin(), d.dones.end(), 0), static_cast<long>(d.steps()) - 1);
  EXPECT_NEAR(d.rewards.front(), r.reward_per_step.front(), 1e-6);

  // led by a policy (zero offsets: PD on the reference) for the first 0.2 s, then the MPC, which
  // alone is recorded: the lead's 10 steps are not in it, the rewards are the run's last ones
  const int obs_dim = static_cast<int>(scenebot::control::Layout(scenebot::control::Ablation{}).dim());
  const auto zero_policy = [&](scenebot::control::ActionRule rule) {
    scenebot::control::Mlp::Layer layer{scenebot::control::Mlp::Matrix::Zero(29, obs_dim), Eigen::VectorXf::Zero(29)};
    return scenebot::control::Policy(scenebot::control::Ablation{}, std::vector<float>(obs_dim, 0.0f),
                                     std::vector<float>(obs_dim, 1.0f), scenebot::control::Mlp({layer}),
                                     std::vector<float>(29, -1.0f), rule);
  };
  const auto lead = zero_policy(scenebot::control::ActionRule::kReferenceOffset);
  rl::Demonstration led;
  const auto r_led = rl::record_mpc_demonstration(stand, mpc, rl::EnvConfig{}, 0.1, 5, led, {}, &lead, 0.2);
  std::printf("led for 0.2 s: %zu of %zu steps recorded (%s)\n", led.steps(), r_led.time_s.size(),
              r_led.ended_by.c_str());
  ASSERT_GT(r_led.time_s.size(), 10u);
  EXPECT_EQ(led.steps(), r_led.time_s.size() - 10);
  EXPECT_EQ(led.expert.size(), led.steps() * scenebot::robot::g1::kNumJoints);
  EXPECT_NEAR(led.rewards.back(), r_led.reward_per_step.back(), 1e-6);
  EXPECT_NEAR(led.rewards.front(), r_led.reward_per_step[10], 1e-6);
  const auto other = zero_policy(scenebot::control::ActionRule::kDefaultOffset);
  EXPECT_THROW(rl::record_mpc_demonstration(stand, mpc, rl::EnvConfig{}, 0.1, 5, led, {}, &other, 0.2),
               std::invalid_argument);

  const std::string npz = (dir / "demos.npz").string();
  rl::Demonstration second = d;
  second.clip = "stand_again";
  rl::write_demonstrations({d, second}, npz);
  const auto back = rl::read_demonstrations(npz);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].clip, "stand_again");
  EXPECT_EQ(back[0].obs, d.obs);
  EXPECT_EQ(back[1].priv, d.priv);
  EXPECT_EQ(back[0].expert, d.expert);
  EXPECT_EQ(back[1].executed, d.executed);
  EXPECT_EQ(back[0].rewards, d.rewards);
  EXPECT_EQ(back[1].dones, d.dones);
  EXPECT_EQ(back[0].layout_version, d.layout_version);
  try {
    rl::read_demonstrations(stand_clip());
    ADD_FAILURE() << "a motion CSV read as demonstrations";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(stand_clip() + ": not a demonstrations file"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// `scenebot eval` and `scenebot render` as a user runs them.
TEST(Eval, CommandsWriteTheTableAndTheVideo) {
  const fs::path dir = temp_dir();
  const std::string suite = tiny_suite(dir);
  Process eval({scenebot_exe(), "eval", "--policy", stand_policy(), "--suite", suite, "-o", (dir / "out").string()});
  ASSERT_EQ(eval.wait(300s), 0) << eval.output();
  std::printf("%s\n", eval.output().c_str());
  for (const char* f : {"table.md", "table.csv", "radar.png", "report.html"})
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / f)) << f;
  std::stringstream report;
  report << std::ifstream(dir / "out/report.html").rdbuf();
  EXPECT_NE(report.str().find("<section id=\"seq-stand\">"), std::string::npos);
  EXPECT_EQ(report.str().find("<video"), std::string::npos);  // no --videos
  std::ifstream csv(dir / "out/table.csv");
  std::stringstream text;
  text << csv.rdbuf();
  EXPECT_NE(text.str().find("category,SceneBot (ours),free,,1,1.0000,"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("labels zeroed at test time"), std::string::npos) << text.str();

  Process bad(
      {scenebot_exe(), "eval", "--policy", stand_policy(), "--suite", suite, "--ablation", "nolabel=x.safetensors"});
  EXPECT_NE(bad.wait(60s), 0);
  EXPECT_NE(bad.output().find("--ablation 'nolabel=x.safetensors'"), std::string::npos) << bad.output();
  Process unmarked({scenebot_exe(), "eval", "--policy", stand_policy(), "--suite", suite, "--ablation",
                    "no-label=" + stand_policy()});
  EXPECT_NE(unmarked.wait(60s), 0);
  EXPECT_NE(unmarked.output().find("--ablation no-label: " + stand_policy() + " was not trained with that switch"),
            std::string::npos)
      << unmarked.output();

  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "ffmpeg not installed (scripts/setup.sh installs it)";
  const std::string mp4 = (dir / "stand.mp4").string();
  const std::string still = (dir / "stand.png").string();
  Process render({scenebot_exe(), "render", stand_policy(), suite, "--sequence", "stand", "-o", mp4, "--work",
                  (dir / "work").string(), "--width", "320", "--height", "240", "--still", still});
  ASSERT_EQ(render.wait(300s), 0) << render.output();
  ASSERT_TRUE(fs::is_regular_file(mp4)) << render.output();
  const auto picture = scenebot::core::read_png(still);
  EXPECT_EQ(picture.width, 320);
  EXPECT_EQ(picture.height, 240);
  // the clip is 2.96 s (90 frames at 30 Hz, 149 at 50 Hz): 148 policy steps, 74 video frames at 25 fps
  Process probe({"/usr/bin/ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                 "stream=nb_read_frames,width,height", "-of", "csv=p=0", mp4});
  ASSERT_EQ(probe.wait(60s), 0) << probe.output();
  std::printf("ffprobe: %s", probe.output().c_str());
  EXPECT_NE(probe.output().find("320,240,74"), std::string::npos) << probe.output();
  // a mirrored sequence is two, by the names of the table: NAME and NAME_mirror
  const std::string mirrored =
      write(dir / "mirrored.yaml",
            "sequences:\n  - {category: free, name: stand, motion: " + stand_clip() + ", fps: 30, mirror: true}\n");
  Process render_mirror({scenebot_exe(), "render", stand_policy(), mirrored, "--sequence", "stand_mirror", "-o", mp4,
                         "--work", (dir / "work").string(), "--width", "160", "--height", "120"});
  ASSERT_EQ(render_mirror.wait(300s), 0) << render_mirror.output();
  EXPECT_NE(render_mirror.output().find("stand_mirror: free, 74 frames"), std::string::npos) << render_mirror.output();
  Process render_wrong({scenebot_exe(), "render", stand_policy(), mirrored, "--sequence", "sit", "-o", mp4});
  EXPECT_NE(render_wrong.wait(60s), 0);
  EXPECT_NE(render_wrong.output().find("no sequence named 'sit' (there are: stand, stand_mirror)"), std::string::npos)
      << render_wrong.output();

  // --videos: a ghost video per sequence, inlined in the report
  Process videos({scenebot_exe(), "eval", "--policy", stand_policy(), "--suite", suite, "-o", (dir / "out2").string(),
                  "--no-zeroed-row", "--videos"});
  ASSERT_EQ(videos.wait(600s), 0) << videos.output();
  EXPECT_TRUE(fs::is_regular_file(dir / "out2/videos/stand.mp4")) << videos.output();
  std::stringstream with_videos;
  with_videos << std::ifstream(dir / "out2/report.html").rdbuf();
  EXPECT_NE(with_videos.str().find("<video"), std::string::npos);
  fs::remove_all(dir);
}

// `scenebot eval --via-dds`: the standing clip through the six deployment services over loopback
// DDS (sim, robot bridge, odometry, fusion, reference, policy) with the standing policy: it stands
// to the clip's end, within centimetres of the reference, as in-process.
TEST(Eval, ViaDdsTheStandingPolicyStands) {
  const char* domain = std::getenv("SCENEBOT_TEST_DOMAIN");
  const fs::path dir = temp_dir();
  const std::string suite = write(
      dir / "suite.yaml", "sequences:\n  - {category: free, name: stand, motion: " + stand_clip() + ", fps: 30}\n");
  Process eval({scenebot_exe(), "eval", "--policy", stand_policy(), "--suite", suite, "-o", (dir / "out").string(),
                "--no-zeroed-row", "--via-dds", "--domain", domain ? domain : "61"});
  ASSERT_EQ(eval.wait(180s), 0) << eval.output();
  std::printf("%s\n", eval.output().c_str());
  std::ifstream csv(dir / "out/table.csv");
  std::string line, row;
  while (std::getline(csv, line)) {
    if (line.rfind("sequence,", 0) == 0) row = line;
  }
  // sequence,method,category,name,1,success,root_pos,root_ori,joint,survived,duration,ended_by,trials,trial_rate
  std::vector<std::string> cells;
  std::stringstream split(row + ",");  // the last (empty: no trials) field counted too
  for (std::string c; std::getline(split, c, ',');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 14u) << row;
  EXPECT_EQ(cells[5], "1") << row;              // success: no fall
  EXPECT_LT(std::stod(cells[6]), 0.10) << row;  // root position error (m): the fused state, not the sim's
  EXPECT_LT(std::stod(cells[8]), 0.10) << row;  // joint error (rad)
  EXPECT_NEAR(std::stod(cells[9]), std::stod(cells[10]), 0.05) << row;  // survived the whole clip
  EXPECT_EQ(cells[11], "clip end") << row;
  fs::remove_all(dir);
}

// The four-category training config (trainer/configs/scenes.yaml) builds the scenes of its clips
// the way the suite does: the climb gets terrain and contact labels, the carry an object with
// hand labels, each generated sit a seat with the pelvis labelled; the walk stays on flat ground.
// `scenebot play` and `scenebot mpc` on a config whose clip builds its scene (a generated sit):
// the scene is built in a scratch folder, played, and the folder removed.
TEST(Eval, PlayAndMpcBuildTheScenesTheyNeed) {
  const fs::path dir = temp_dir();
  const std::string cfg = write(dir / "sit.yaml",
                                "iterations: 1\noutput: out\nmotions:\n"
                                "  - {name: sit_0.40, generate: sit, seat_height_m: 0.40}\n");
  const std::string trace = (dir / "trace.csv").string();
  Process play({scenebot_exe(), "play", stand_policy(), cfg, "--trace", trace});
  ASSERT_EQ(play.wait(300s), 0) << play.output();
  EXPECT_NE(play.output().find("| sit_0.40 | "), std::string::npos) << play.output();
  EXPECT_NE(play.output().find("wrote " + trace + " ("), std::string::npos) << play.output();
  EXPECT_TRUE(fs::is_regular_file(trace));
  Process mpc({scenebot_exe(), "mpc", cfg, "--rollouts", "2", "--horizon", "0.04", "--noise", "0", "--trace", trace});
  ASSERT_EQ(mpc.wait(300s), 0) << mpc.output();
  EXPECT_NE(mpc.output().find("| sit_0.40 | "), std::string::npos) << mpc.output();
  EXPECT_NE(mpc.output().find("wrote " + trace + " ("), std::string::npos) << mpc.output();
  // a trace that could not be written is refused before the run
  Process nowhere({scenebot_exe(), "play", stand_policy(), cfg, "--trace", (dir / "missing" / "t.csv").string()});
  EXPECT_NE(nowhere.wait(60s), 0);
  EXPECT_NE(nowhere.output().find("no folder " + (dir / "missing").string()), std::string::npos) << nowhere.output();
  EXPECT_EQ(nowhere.output().find("| sit_0.40 | "), std::string::npos) << nowhere.output();
  for (const int pid : {play.pid(), mpc.pid()}) {
    EXPECT_FALSE(fs::exists(fs::temp_directory_path() / ("scenebot_play_" + std::to_string(pid) + "_scenes")));
  }
  fs::remove_all(dir);
}

// The MPC without a policy: `scenebot eval --mpc` scores the suite with it (a row of its own),
// `scenebot check --mpc` puts whether it tracks each training clip to the end beside the check.
TEST(Eval, TheMpcHasARowInTheTableAndAColumnInTheCheck) {
  const fs::path dir = temp_dir();
  const std::string suite = write(
      dir / "suite.yaml", "sequences:\n  - {category: free, name: stand, motion: " + stand_clip() + ", fps: 30}\n");
  const std::vector<std::string> small{"--mpc-rollouts", "4", "--mpc-horizon", "0.3"};
  std::vector<std::string> eval{scenebot_exe(), "eval", "--suite", suite, "--mpc", "-o", (dir / "eval").string()};
  eval.insert(eval.end(), small.begin(), small.end());
  Process e(eval);
  ASSERT_EQ(e.wait(300s), 0) << e.output();
  EXPECT_NE(e.output().find("| MPC (simulation only) | 100 % (1/1) |"), std::string::npos) << e.output();
  std::ifstream csv(dir / "eval" / "table.csv");
  const std::string table((std::istreambuf_iterator<char>(csv)), std::istreambuf_iterator<char>());
  EXPECT_NE(table.find("sequence,MPC (simulation only),free,stand,1,1,"), std::string::npos) << table;

  Process none({scenebot_exe(), "eval", "--suite", suite, "-o", (dir / "none").string()});
  EXPECT_EQ(none.wait(60s), 1);
  EXPECT_NE(none.output().find("give --policy, --mpc or both"), std::string::npos) << none.output();

  const std::string cfg =
      write(dir / "stand.yaml",
            "iterations: 1\noutput: out\nmotions:\n  - {name: stand, motion: " + stand_clip() + ", fps: 30}\n");
  std::vector<std::string> check{scenebot_exe(), "check", "--train", cfg, "--mpc"};
  check.insert(check.end(), small.begin(), small.end());
  Process c(check);
  ASSERT_EQ(c.wait(300s), 0) << c.output();
  EXPECT_NE(c.output().find("feasible    to the end"), std::string::npos) << c.output();
  EXPECT_NE(c.output().find("the MPC tracked 1 of 1 to the end"), std::string::npos) << c.output();
  fs::remove_all(dir);
}

// A reconstructed clip with `mirror`: its mirror rebuilds its own scene from the mirrored motion:
// the boxes mirrored through the x-z plane, the left foot's labels the right foot's. In a suite
// the line is two sequences.
TEST(Eval, MirroredSceneClipsRebuildTheirMirroredScene) {
  if (!scenebot::data::shared_data_dir()) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const std::string suite = write(
      dir / "suite.yaml",
      "sequences:\n  - {category: terrain, name: climb, reconstruct: true, mirror: true, fps: 120, end_s: 8,\n"
      "     motion: \"data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy\"}\n");
  const auto clips = rl::prepare_suite(rl::load_eval_suite(suite), dir.string());
  ASSERT_EQ(clips.size(), 2u);
  const rl::Clip& a = clips[0].clip;
  const rl::Clip& b = clips[1].clip;
  EXPECT_EQ(b.name, "climb_mirror");
  EXPECT_EQ(clips[1].category, rl::Category::kTerrain);
  ASSERT_EQ(a.motion.num_frames(), b.motion.num_frames());
  for (int f = 0; f < a.motion.num_frames(); f += 25) {
    const auto i = static_cast<std::size_t>(f);
    EXPECT_NEAR(b.motion.root_pos_w[i].y(), -a.motion.root_pos_w[i].y(), 1e-6) << "frame " << f;
    EXPECT_NEAR(b.motion.root_pos_w[i].x(), a.motion.root_pos_w[i].x(), 1e-6) << "frame " << f;
  }
  int same = 0, labelled = 0;  // left foot x terrain (4) against right foot x terrain (6)
  for (std::size_t f = 0; f < a.labels.size(); ++f) {
    labelled += a.labels[f][6] != 0;
    same += a.labels[f][6] != 0 && b.labels[f][4] != 0;
  }
  std::printf("right foot on terrain %d frames, the mirror's left foot on those %d\n", labelled, same);
  ASSERT_GT(labelled, 100);
  EXPECT_GE(same, labelled * 95 / 100);
  const auto ga = scenebot::scene::read_scene_geometry(a.scene);
  const auto gb = scenebot::scene::read_scene_geometry(b.scene);
  ASSERT_EQ(ga.terrain.size(), gb.terrain.size());
  ASSERT_GE(ga.terrain.size(), 1u);
  for (std::size_t k = 0; k < ga.terrain.size(); ++k) {
    bool found = false;  // a box of the mirror at (x, -y) with the same top
    for (const auto& m : gb.terrain) {
      found =
          found ||
          (std::abs(m.top_m - ga.terrain[k].top_m) < 0.01 && std::abs(m.min.y() + ga.terrain[k].max.y()) < 0.02 &&
           std::abs(m.max.y() + ga.terrain[k].min.y()) < 0.02 && std::abs(m.min.x() - ga.terrain[k].min.x()) < 0.02);
    }
    EXPECT_TRUE(found) << "box " << k << " top " << ga.terrain[k].top_m << " has no mirror";
  }
  fs::remove_all(dir);
}

namespace {
// The suite's box carry (its scene rebuilt in `dir`), as one object sequence.
rl::Clip box_carry(const fs::path& dir) {
  const std::string suite = write(dir / "suite.yaml",
                                  "sequences:\n  - {category: object, name: carry, reconstruct: true,\n"
                                  "     motion: \"data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz\"}\n");
  return rl::prepare_suite(rl::load_eval_suite(suite), dir.string()).at(0).clip;
}
}  // namespace

// A robot that lives through the box carry without taking the box (the standing policy, the fall
// rules off: it ends on the floor, as a policy that stood still while the box went on): the magic
// force never lets go, the object is not held, and the time it counts as kept (what the trainer
// judges a clip with an object by) ends at the labels' first frame with both wrists on the box.
TEST(Eval, StandingThroughACarryKeepsTheBoxOnlyUntilTheGrasp) {
  if (!scenebot::data::shared_data_dir()) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const rl::Clip clip = box_carry(dir);
  int grasp = -1;
  for (std::size_t f = 0; f < clip.labels.size() && grasp < 0; ++f) {
    if (clip.labels[f][1] && clip.labels[f][3]) grasp = static_cast<int>(f);
  }
  ASSERT_GT(grasp, 0);
  const auto policy = scenebot::control::Policy::load(stand_policy());
  const rl::PlayResult r = rl::play(clip, policy, rl::EnvConfig{.fall_height_error_m = 10, .fall_tilt = 10});
  std::printf("survived %.2f of %.2f s (%s), grasp at %.2f s, kept %.2f s, released %d\n", r.survived_s, r.duration_s,
              r.ended_by.c_str(), grasp / scenebot::control::kPolicyHz, r.object_kept_s, r.object_released);
  EXPECT_TRUE(r.has_object);
  EXPECT_FALSE(r.object_released);
  EXPECT_FALSE(r.object_held);
  EXPECT_NEAR(r.object_kept_s, std::min(r.survived_s, grasp / scenebot::control::kPolicyHz), 1e-9);
  EXPECT_NEAR(r.survived_s, r.duration_s, 1e-9);
  EXPECT_GT(r.survived_s, r.object_kept_s + 5);  // it lives well past the grasp it never makes
  fs::remove_all(dir);
}

// The MPC's object term (MpcOptions::object_weight) on the box carry, 1 s from 5 frames before the
// grasp: a plan of zeros (no noise, no feedback) returns the training reward of those steps, less
// one per step inside the grasp while the assist still holds the box (and error / 0.2 m per step
// once it has let go), as a copy of the plant stepped by hand counts them. PD on the reference
// never takes the box: the assist holds it through all 46 steps from the grasp's first frame.
TEST(Eval, TheMpcsObjectTermCostsTheStepsTheHandsHaveNotTakenTheBox) {
  if (!scenebot::data::shared_data_dir()) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const rl::Clip clip = box_carry(dir);
  const auto options = rl::play_options(rl::EnvConfig{.fall_height_error_m = 10, .fall_tilt = 10},
                                        scenebot::control::ActionRule::kReferenceOffset);
  scenebot::sim::TrackingEnv plant(clip.scene, clip.motion, clip.labels, options);
  const int grasp = plant.reference()->grasp_first;
  ASSERT_GT(grasp, 5);
  plant.reset(grasp - 5);
  double reward = 0, cost = 0;
  int held_by_the_assist = 0;
  scenebot::sim::TrackingEnv copy(clip.scene, plant.reference(), options);
  copy.copy_state_from(plant);
  const std::vector<float> zeros(29, 0.0f);
  int let_go = 0;
  for (int k = 0; k < 50; ++k) {  // 1 s
    reward += copy.step(zeros).reward;
    const auto* assist = copy.object_assist();
    ASSERT_NE(assist, nullptr);
    if (!assist->released()) {
      held_by_the_assist += copy.frame() >= grasp;
      cost += copy.frame() >= grasp;
    } else {
      ++let_go;
      cost += assist->position_error(copy.robot().data(), copy.frame() / scenebot::control::kPolicyHz) / 0.2;
    }
  }
  EXPECT_EQ(held_by_the_assist, 46);
  EXPECT_EQ(let_go, 0);
  auto best_return = [&](double weight) {
    scenebot::sim::MpcOptions o{.rollouts = 2,
                                .horizon_s = 1.0,
                                .noise = 0,
                                .feedback = 0,
                                .balance = 0,
                                .prior = nullptr,
                                .object_weight = weight,
                                .threads = 1};
    scenebot::sim::TrackingMpc mpc(
        [&] { return std::make_unique<scenebot::sim::TrackingEnv>(clip.scene, plant.reference(), options); }, o);
    std::vector<float> action(29);
    mpc.plan(plant, action);
    return mpc.stats().best_return;
  };
  std::printf("50 steps from frame %d: reward %.3f, object cost %.3f (%d steps held by the assist, %d let go)\n",
              grasp - 5, reward, cost, held_by_the_assist, let_go);
  EXPECT_NEAR(best_return(0), reward, 1e-6);
  EXPECT_NEAR(best_return(1), reward - cost, 1e-6);
  EXPECT_NEAR(best_return(2.5), reward - 2.5 * cost, 1e-6);
  fs::remove_all(dir);
}

// A clip that builds its scene, moved 3 m and turned a quarter turn (`move:`, `turn_deg:`; `scenebot
// play --move/--turn`): its seat is rebuilt around the moved motion (the box's centre turned and
// shifted, its extents swapped, the same top) and the committed sitting expert sits on it as it
// sits where the clip was (a policy that does not know where the world's origin is). A given scene
// cannot move.
TEST(Eval, AMovedAndTurnedSitBuildsItsSeatThereAndPlaysTheSame) {
  const fs::path dir = temp_dir();
  const std::string cfg = write(dir / "sit.yaml",
                                "iterations: 1\noutput: out\nmotions:\n"
                                "  - {name: here, generate: sit, seat_height_m: 0.40}\n"
                                "  - {name: there, generate: sit, seat_height_m: 0.40, move: [3, -2], turn_deg: 90}\n");
  const rl::TrainConfig config = rl::load_train_config(cfg);
  const auto clips = rl::load_clips(config, (dir / "scenes").string());
  ASSERT_EQ(clips.size(), 2u);
  const auto here = scenebot::scene::read_scene_geometry(clips[0].scene);
  const auto there = scenebot::scene::read_scene_geometry(clips[1].scene);
  ASSERT_EQ(here.terrain.size(), 1u);
  ASSERT_EQ(there.terrain.size(), 1u);
  const auto& a = here.terrain[0];
  const auto& b = there.terrain[0];
  const Eigen::Vector2d centre = (a.min + a.max) / 2, size = a.max - a.min;
  const Eigen::Vector2d want = Eigen::Vector2d(-centre.y(), centre.x()) + Eigen::Vector2d(3, -2);
  std::printf("seat at (%.3f, %.3f), moved: (%.3f, %.3f), want (%.3f, %.3f); top %.3f / %.3f m\n", centre.x(),
              centre.y(), (b.min + b.max).x() / 2, (b.min + b.max).y() / 2, want.x(), want.y(), a.top_m, b.top_m);
  EXPECT_LT(((b.min + b.max) / 2 - want).norm(), 0.01);
  EXPECT_NEAR((b.max - b.min).x(), size.y(), 0.01);
  EXPECT_NEAR((b.max - b.min).y(), size.x(), 0.01);
  EXPECT_NEAR(b.top_m, a.top_m, 0.005);
  EXPECT_EQ(clips[0].labels, clips[1].labels);
  const auto policy = scenebot::control::Policy::load(std::string(SCENEBOT_SOURCE_DIR) +
                                                      "/trainer/policies/sit/policy_best.safetensors");
  const rl::PlayResult p = rl::play(clips[0], policy, config.env), q = rl::play(clips[1], policy, config.env);
  std::printf("here %.2f s (%s, seated %d), E_root %.4f m; there %.2f s (%s, seated %d), E_root %.4f m\n", p.survived_s,
              p.ended_by.c_str(), p.seat_touched, p.root_error_m, q.survived_s, q.ended_by.c_str(), q.seat_touched,
              q.root_error_m);
  EXPECT_NEAR(q.survived_s, p.survived_s, 0.1);
  EXPECT_EQ(q.seat_touched, p.seat_touched);
  EXPECT_NEAR(q.root_error_m, p.root_error_m, 0.01);
  EXPECT_NEAR(q.joint_error_rad, p.joint_error_rad, 0.01);

  std::ofstream(dir / "box.xml") << "<mujoco/>";
  std::ofstream(dir / "m.csv") << "0";
  try {
    rl::load_train_config(write(dir / "bad.yaml", "motions:\n  - {motion: m.csv, scene: box.xml, turn_deg: 30}\n"));
    ADD_FAILURE() << "a given scene was moved";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("motions[0].turn_deg': a clip with a given scene cannot be moved"),
              std::string::npos)
        << e.what();
  }
  try {
    rl::load_train_config(write(dir / "bad2.yaml", "motions:\n  - {motion: m.csv, move: [1]}\n"));
    ADD_FAILURE() << "a move of one number was read";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("motions[0].move"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Eval, TrainingClipsBuildTheirScenes) {
  if (!scenebot::data::shared_data_dir()) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  rl::TrainConfig config = rl::load_train_config(std::string(SCENEBOT_SOURCE_DIR) + "/trainer/configs/scenes.yaml");
  ASSERT_EQ(config.motions.size(), 5u);
  const fs::path dir = temp_dir();
  const std::vector<rl::Clip> clips = rl::load_clips(config, (dir / "scenes").string());
  ASSERT_EQ(clips.size(), 5u);
  // labels per clip: frames with any label, frames with a hand label, frames with the pelvis label
  for (const rl::Clip& c : clips) {
    int any = 0, hands = 0, pelvis = 0;
    for (const auto& l : c.labels) {
      any += std::any_of(l.begin(), l.end(), [](std::uint8_t v) { return v != 0; });
      hands += l[0] || l[1] || l[2] || l[3];
      pelvis += l[8] || l[9];
    }
    std::printf("%-15s %5d frames, labelled %4d, hands %4d, pelvis %4d, scene %s\n", c.name.c_str(),
                c.motion.num_frames(), any, hands, pelvis, c.origin.c_str());
    if (c.name == "walk1_subject1") {
      EXPECT_EQ(any, 0);
      EXPECT_NE(c.scene.find("g1_flat.xml"), std::string::npos);
    } else {
      EXPECT_TRUE(fs::exists(dir / "scenes" / c.name / "scene.xml")) << c.name;
      EXPECT_EQ(c.scene, (dir / "scenes" / c.name / "scene.xml").string());
      EXPECT_EQ(static_cast<int>(c.labels.size()), c.motion.num_frames()) << c.name;
    }
    if (c.name == "climb_seq_1") {
      EXPECT_GT(any, c.motion.num_frames() / 2);
    } else if (c.name == "largebox_003") {
      EXPECT_GT(hands, 50);
    } else if (c.name.rfind("sit_", 0) == 0) {
      EXPECT_GT(pelvis, 50);  // 2 s seated
    }
  }
  fs::remove_all(dir);
}

// The general walking recipe (trainer/configs/walk_many.yaml): 15 excerpts and their left/right
// mirrors, none of them the suite's held-out free-space excerpts, and 4 validation clips that
// overlap neither the training clips nor the suite; a mirrored clip walks the reflected path; a
// clip with a scene cannot be mirrored (the scene is not).
TEST(Eval, WalkingRecipeMirrorsItsClipsAndLeavesTheSuiteOut) {
  if (!scenebot::data::shared_data_dir()) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const rl::TrainConfig config =
      rl::load_train_config(std::string(SCENEBOT_SOURCE_DIR) + "/trainer/configs/walk_many.yaml");
  ASSERT_EQ(config.motions.size(), 15u);
  ASSERT_EQ(config.validation.size(), 4u);
  const std::vector<rl::Clip> clips = rl::load_clips(config);
  ASSERT_EQ(clips.size(), 30u);
  for (std::size_t i = 0; i < clips.size(); i += 2) {
    const rl::Clip &a = clips[i], &b = clips[i + 1];
    EXPECT_EQ(b.name, a.name + "_mirror");
    ASSERT_EQ(a.motion.num_frames(), b.motion.num_frames());
    for (int f = 0; f < a.motion.num_frames(); f += 97) {
      const auto k = static_cast<std::size_t>(f);
      EXPECT_NEAR(b.motion.root_pos_w[k].y(), -a.motion.root_pos_w[k].y(), 1e-12);
      EXPECT_NEAR(b.motion.joint_pos[k][3], a.motion.joint_pos[k][9], 1e-12);   // left knee <- right knee
      EXPECT_NEAR(b.motion.joint_pos[k][1], -a.motion.joint_pos[k][7], 1e-12);  // left hip roll <- -right hip roll
    }
  }
  // the suite's free-space excerpts other than the training walk are held out
  const rl::EvalSuite suite =
      rl::load_eval_suite(std::string(SCENEBOT_SOURCE_DIR) + "/trainer/configs/eval_suite.yaml");
  int free = 0;
  for (const auto& s : suite.sequences) {
    if (s.category != rl::Category::kFree) continue;
    ++free;
    for (const auto& m : config.motions) {
      if (m.motion != s.clip.motion || (m.start_s == 0 && m.end_s == 12))
        continue;  // walk1_subject1 0-12 s: the training walk
      const bool overlap = m.start_s < s.clip.end_s && s.clip.start_s < m.end_s;
      EXPECT_FALSE(overlap) << m.name << " overlaps the suite's " << s.clip.name;
    }
    for (const auto& v : config.validation) {
      EXPECT_FALSE(v.motion == s.clip.motion && v.start_s < s.clip.end_s && s.clip.start_s < v.end_s)
          << "validation clip " << v.name << " overlaps the suite's " << s.clip.name;
    }
  }
  EXPECT_GE(free, 10);
  for (const auto& v : config.validation) {
    for (const auto& m : config.motions) {
      const double m_end = m.end_s > 0 ? m.end_s : 1e9;
      EXPECT_FALSE(v.motion == m.motion && v.start_s < m_end && m.start_s < v.end_s)
          << "validation clip " << v.name << " overlaps the training clip " << m.name;
    }
  }
  // no mirror for a clip with a scene
  const fs::path dir = temp_dir();
  {
    std::ofstream out(dir / "bad.yaml");
    out << "motions:\n  - {motion: " << clips.front().name << ".csv, scene: box.xml, mirror: true}\n";
  }
  std::ofstream(dir / (clips.front().name + ".csv")) << "0";
  std::ofstream(dir / "box.xml") << "<mujoco/>";
  try {
    rl::load_train_config((dir / "bad.yaml").string());
    ADD_FAILURE() << "a mirrored clip with a scene was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("motions[0].mirror': a clip with a given scene cannot be mirrored"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}
