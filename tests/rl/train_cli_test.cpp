// `scenebot train` and `scenebot-worker` as a user runs them, on a tiny task (a 3 s walking
// excerpt, a small network): the reward rises, a SIGKILLed run resumes to exactly the numbers of
// an uninterrupted one, a rollout worker killed mid-run costs throughput only, and bad input is
// refused with the file and field named.
#include <gtest/gtest.h>

#include <signal.h>
#include <algorithm>
#include <cstdio>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/control/policy.hpp"
#include "scenebot/core/data.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using scenebot::testing::Process;

namespace {

std::string scenebot_exe() { return scenebot::testing::bin_dir() + "/../scenebot"; }
std::string worker_exe() { return scenebot::testing::bin_dir() + "/../scenebot-worker"; }

fs::path temp_dir() {
  char tmpl[] = "/tmp/scenebot_train_XXXXXX";
  return fs::path(mkdtemp(tmpl));
}

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 77;
}

struct Tiny {
  int envs = 6, steps = 16, checkpoint_every = 4, iterations = 20;
  std::string extra = "";         ///< more top-level YAML
  std::string more_motions = "";  ///< more entries of 'motions' after the first
};

/// A tiny training config in `dir` on `clip` (a G1 CSV at 30 Hz, its first 3 s); returns its path.
std::string write_config(const fs::path& dir, const std::string& clip, const Tiny& t = {}) {
  const fs::path path = dir / "train.yaml";
  std::ofstream out(path);
  out << "seed: 3\niterations: " << t.iterations << "\noutput: out\ncheckpoint_every: " << t.checkpoint_every
      << "\nenvs: " << t.envs << "\nthreads: 2\nsteps_per_env: " << t.steps << "\nworker_timeout_s: 4\n"
      << "ppo: {hidden: [32, 32], epochs: 3, minibatches: 2, init_noise_std: 0.5, torch_threads: 1}\n"
      << "transport: {domain_id: " << test_domain() << "}\n"
      << t.extra << "motions:\n  - {motion: " << clip << ", fps: 30, end_s: 3}\n"
      << t.more_motions;
  return path.string();
}

/// A standing clip: the first frame of Unitree's walk1 retarget held for 4 s.
std::string write_stand_clip(const fs::path& dir, const std::string& walk) {
  std::ifstream in(walk);
  std::string first;
  std::getline(in, first);
  const fs::path path = dir / "stand.csv";
  std::ofstream out(path);
  for (int i = 0; i < 120; ++i) out << first << "\n";
  return path.string();
}

using Table = std::vector<std::vector<std::string>>;
Table read_csv(const fs::path& path) { return scenebot::testing::read_csv_cells(path.string()); }

int column(const Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.at(0).size(); ++i) {
    if (t[0][i] == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// The metrics file as a run from before the column `name` existed wrote it.
void drop_column(const fs::path& path, const std::string& name) {
  const Table t = read_csv(path);
  const auto c = static_cast<std::size_t>(column(t, name));
  std::ofstream out(path, std::ios::trunc);
  for (const auto& row : t) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i != c) out << (i == 0 || (c == 0 && i == 1) ? "" : ",") << row[i];
    }
    out << "\n";
  }
}

std::optional<std::string> walk_clip() { return scenebot::data::shared_data_file("g1_lafan1_csv/walk1_subject1.csv"); }

}  // namespace

TEST(TrainCli, RewardRisesOnATinyTask) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  // standing, 16 envs x 32 steps, no restarts within the 20 iterations
  const std::string cfg =
      write_config(dir, write_stand_clip(dir, *clip),
                   {.envs = 16, .steps = 32, .checkpoint_every = 20, .iterations = 20, .extra = ""});
  Process p({scenebot_exe(), "train", cfg});
  ASSERT_EQ(p.wait(600s), 0) << p.output();
  const Table t = read_csv(dir / "out" / "metrics.csv");
  ASSERT_EQ(t.size(), 21u) << "header + 20 iterations";
  const int r = column(t, "mean_reward");
  // iteration 0 starts every env on the reference (the best it gets): compare 1-5 with 15-19
  double first = 0, last = 0;
  for (int i = 2; i <= 6; ++i) first += std::stod(t[static_cast<std::size_t>(i)][static_cast<std::size_t>(r)]) / 5;
  for (int i = 16; i <= 20; ++i) last += std::stod(t[static_cast<std::size_t>(i)][static_cast<std::size_t>(r)]) / 5;
  std::printf("mean reward per step: iterations 1-5 %.3f, 15-19 %.3f\n", first, last);
  EXPECT_GT(last, first + 0.05) << "mean reward per step, iterations 1-5 vs 15-19";
  EXPECT_TRUE(fs::exists(dir / "out" / "policy.safetensors"));
  EXPECT_GT(fs::file_size(dir / "out" / "curves.png"), 1000u);
  fs::remove_all(dir);
}

TEST(TrainCli, ResumesExactlyAfterSigkill) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path a = temp_dir(), b = temp_dir();
  // with a root assist annealed over iterations 2-6 and an evaluation at every checkpoint (every 2
  // iterations: the 4th, after iteration 7, is the first that judges the run by its worst of 4):
  // the resumed run continues the schedule and the window of evaluations on record
  const Tiny tiny{.checkpoint_every = 2,
                  .extra = "eval_every: 2\nenv: {root_assist: {scale: 0.8, from_iteration: 2, until_iteration: 6}}\n"};
  Process whole({scenebot_exe(), "train", write_config(a, *clip, tiny), "--iterations", "8"});
  ASSERT_EQ(whole.wait(300s), 0) << whole.output();

  // the same run, killed without warning once its first checkpoint (iteration 2) is on disk
  const std::string cfg = write_config(b, *clip, tiny);
  {
    Process killed({scenebot_exe(), "train", cfg, "--iterations", "8"});
    const fs::path ckpt = b / "out" / "checkpoint.pt";
    for (int i = 0; i < 3000 && !fs::exists(ckpt); ++i) std::this_thread::sleep_for(10ms);
    ASSERT_TRUE(fs::exists(ckpt)) << killed.output();
    killed.kill_now(SIGKILL);
    killed.wait(10s);
  }
  // it died between its first checkpoint and its second: 2 iterations on record
  ASSERT_EQ(read_csv(b / "out" / "metrics.csv").size(), 3u);
  // written by a build from before the joint-position reward term: its rows are kept, by name
  drop_column(b / "out" / "metrics.csv", "joint_position");
  Process resumed({scenebot_exe(), "train", cfg, "--iterations", "8"});
  ASSERT_EQ(resumed.wait(300s), 0) << resumed.output();
  EXPECT_NE(resumed.output().find("resumed"), std::string::npos) << resumed.output();
  const Table ta = read_csv(a / "out" / "metrics.csv"), tb = read_csv(b / "out" / "metrics.csv");
  ASSERT_EQ(ta.size(), 9u);
  ASSERT_EQ(tb.size(), 9u);
  ASSERT_EQ(ta[0], tb[0]);
  // every learning number of every iteration; not the timings
  int compared = 0;
  for (std::size_t row = 1; row < ta.size(); ++row) {
    for (const char* name : {"iteration", "mean_reward", "body_position", "episodes", "value_loss", "surrogate", "kl",
                             "learning_rate", "noise_std", "episode_length_s", "root_assist", "eval_survived_s",
                             "eval_root_error_m", "eval_survived_share", "eval_judged_share"}) {
      const auto c = static_cast<std::size_t>(column(ta, name));
      EXPECT_EQ(ta[row][c], tb[row][c]) << name << " at iteration " << row - 1;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 120);
  const auto joint = static_cast<std::size_t>(column(tb, "joint_position"));
  EXPECT_EQ(tb[1][joint], "0");  // the rows from the older file: 0 for the column they lacked
  EXPECT_EQ(tb[2][joint], "0");
  EXPECT_GT(std::stod(tb[3][joint]), 0.0);
  EXPECT_EQ(tb[3][joint], ta[3][joint]);
  // evaluated after iterations 1, 3, 5 and 7: a survival within the 3 s clip, carried to the next
  // rows; judged (the worst share of the last 4) only from the 4th on
  const auto survived = static_cast<std::size_t>(column(ta, "eval_survived_s"));
  const auto judged = static_cast<std::size_t>(column(ta, "eval_judged_share"));
  const auto share_col = static_cast<std::size_t>(column(ta, "eval_survived_share"));
  EXPECT_EQ(std::stod(ta[1][survived]), 0.0);
  EXPECT_GT(std::stod(ta[2][survived]), 0.0);
  EXPECT_LE(std::stod(ta[2][survived]), 3.0);
  EXPECT_EQ(ta[3][survived], ta[2][survived]);
  EXPECT_EQ(std::stod(ta[7][judged]), -1.0);
  double worst = 1.0;
  for (std::size_t row : {2u, 4u, 6u, 8u}) worst = std::min(worst, std::stod(ta[row][share_col]));
  EXPECT_NEAR(std::stod(ta[8][judged]), worst, 1e-5);
  const auto best = scenebot::control::Policy::load((a / "out" / "policy_best.safetensors").string());
  const double share = std::stod(best.metadata().at("eval_survived_share"));
  EXPECT_NEAR(share, worst, 1e-5);  // the worst of the 4, not the newest
  EXPECT_EQ(best.metadata().at("eval_judged_over"), "4");
  EXPECT_TRUE(fs::exists(b / "out" / "policy_best.safetensors"));
  const auto assist = static_cast<std::size_t>(column(ta, "root_assist"));
  const double expected[] = {0.8, 0.8, 0.8, 0.6, 0.4, 0.2, 0, 0};
  for (std::size_t it = 0; it < 8; ++it)
    EXPECT_NEAR(std::stod(ta[it + 1][assist]), expected[it], 1e-6) << "iteration " << it;
  fs::remove_all(a);
  fs::remove_all(b);
}

// A run judged on its training clips, resumed with a clip added to 'motions' and held-out
// 'validation' clips: the added clip starts fresh, the evaluations play the validation clips
// (eval_set 1), the judging window restarts (no judgement until 4 of them), the policy_best that
// was judged on the training clips is played on the validation clips at the start, and a
// judgement replaces it only where better on those. Clips reordered since the checkpoint are
// refused by name.
TEST(TrainCli, ValidationClipsJudgeTheRunAndClipsAddedLaterStartFresh) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  Tiny tiny{.checkpoint_every = 2, .extra = "eval_every: 2\n"};
  const std::string cfg = write_config(dir, *clip, tiny);
  Process first({scenebot_exe(), "train", cfg, "--iterations", "8"});
  ASSERT_EQ(first.wait(300s), 0) << first.output();
  const fs::path best = dir / "out" / "policy_best.safetensors";
  ASSERT_TRUE(fs::exists(best));
  EXPECT_EQ(scenebot::control::Policy::load(best.string()).metadata().count("eval_set"), 1u);
  EXPECT_EQ(scenebot::control::Policy::load(best.string()).metadata().at("eval_set"), "training");

  tiny.more_motions = "  - {name: later, motion: " + *clip + ", fps: 30, start_s: 3, end_s: 6}\n";
  tiny.extra += "validation:\n  - {name: held_out_a, motion: " + *clip + ", fps: 30, start_s: 6, end_s: 8}\n" +
                "  - {name: held_out_b, motion: " + *clip + ", fps: 30, start_s: 8, end_s: 10}\n";
  write_config(dir, *clip, tiny);
  Process resumed({scenebot_exe(), "train", cfg, "--iterations", "16"});
  ASSERT_EQ(resumed.wait(300s), 0) << resumed.output();
  EXPECT_NE(resumed.output().find("1 clip(s) added to 'motions' since the checkpoint start fresh"), std::string::npos)
      << resumed.output();
  EXPECT_NE(resumed.output().find("(mean over 2 validation clip(s))"), std::string::npos) << resumed.output();
  const Table t = read_csv(dir / "out" / "metrics.csv");
  ASSERT_EQ(t.size(), 17u);
  const auto set = static_cast<std::size_t>(column(t, "eval_set"));
  const auto judged = static_cast<std::size_t>(column(t, "eval_judged_share"));
  for (std::size_t row = 1; row <= 8; ++row) EXPECT_EQ(t[row][set], "0") << "iteration " << row - 1;
  for (std::size_t row = 9; row <= 16; ++row) EXPECT_EQ(t[row][set], "1") << "iteration " << row - 1;
  EXPECT_GE(std::stod(t[8][judged]), 0.0);  // judged on the training clips after iteration 7
  for (std::size_t row = 9; row <= 15; ++row) EXPECT_EQ(std::stod(t[row][judged]), -1.0) << "iteration " << row - 1;
  EXPECT_GE(std::stod(t[16][judged]), 0.0);  // the 4th validation evaluation, after iteration 15
  // the first run's best, played on the validation clips before the first resumed iteration
  const std::string out = resumed.output();
  const std::string rejudged = "on the validation clips: share ";
  const std::size_t at = out.find(rejudged);
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_LT(at, out.find("iteration 8:")) << out;
  const double old_share = std::stod(out.substr(at + rejudged.size()));
  const double new_share = std::stod(t[16][judged]);
  const auto judged_best = scenebot::control::Policy::load(best.string());
  EXPECT_EQ(judged_best.metadata().at("eval_set"), "validation");
  const double kept_share = std::stod(judged_best.metadata().at("eval_survived_share"));
  if (new_share > old_share + 1e-3) {  // the resumed run's judgement is better on the held-out clips
    EXPECT_EQ(judged_best.metadata().at("iteration"), "15");
    EXPECT_NE(judged_best.metadata().at("clips").find("later"), std::string::npos);
    EXPECT_NEAR(kept_share, new_share, 1e-5);
  } else if (new_share < old_share - 1e-3) {  // the first run's best stays, with its held-out judgement
    EXPECT_NE(judged_best.metadata().at("iteration"), "15");
    EXPECT_EQ(judged_best.metadata().at("clips").find("later"), std::string::npos);
    EXPECT_NEAR(kept_share, old_share, 1e-3);
  }

  // the added clip moved to the front: the checkpoint's clips are no longer the first ones
  std::string text;
  {
    std::ifstream in(cfg);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string later = tiny.more_motions;
  text.erase(text.find(later), later.size());
  text.insert(text.find("motions:\n") + 9, later);
  { std::ofstream(dir / "reordered.yaml") << text; }
  Process reordered({scenebot_exe(), "train", (dir / "reordered.yaml").string(), "--iterations", "18"});
  EXPECT_NE(reordered.wait(120s), 0);
  EXPECT_NE(
      reordered.output().find(
          "clip 1 was 'walk1_subject1', the config has 'later' (clips may only be added at the end of 'motions')"),
      std::string::npos)
      << reordered.output();
  fs::remove_all(dir);
}

TEST(TrainCli, AKilledWorkerCostsThroughputOnly) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const std::string cfg = write_config(dir, *clip, Tiny{6, 16, 4, 20, "workers: 2\n"});
  Process learner({scenebot_exe(), "train", cfg, "--iterations", "8"});
  Process w1({worker_exe(), cfg, "--name", "w1", "--envs", "3"});
  Process w2({worker_exe(), cfg, "--name", "w2", "--envs", "3"});
  // let both answer a few requests, then kill one while it is rolling out
  ASSERT_TRUE(learner.wait_for_output("iteration 2:", 120s)) << learner.output();
  w2.kill_now(SIGKILL);
  ASSERT_EQ(learner.wait(300s), 0) << learner.output();
  w1.kill_now(SIGTERM);
  EXPECT_EQ(w1.wait(20s), 0) << w1.output();
  const Table t = read_csv(dir / "out" / "metrics.csv");
  ASSERT_EQ(t.size(), 9u) << "every iteration completed";
  const auto batches = static_cast<std::size_t>(column(t, "batches"));
  const auto samples = static_cast<std::size_t>(column(t, "samples"));
  EXPECT_EQ(t[1][batches], "2");
  EXPECT_EQ(t[1][samples], "96");  // 2 workers x 3 envs x 16 steps
  EXPECT_EQ(t[8][batches], "1");   // after the kill: the survivor alone
  EXPECT_EQ(t[8][samples], "48");
  fs::remove_all(dir);
}

// --seed: the config's seed, overridden. The same seed given on the command line repeats the
// config's run number for number; another seed gives another run (a second seed of a recipe
// without a copy of its config).
TEST(TrainCli, TheSeedFlagOverridesTheConfigs) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const std::string cfg = write_config(dir, *clip, {.iterations = 3});  // seed: 3
  const auto rewards = [&](const std::vector<std::string>& extra, const std::string& out) {
    std::vector<std::string> args{scenebot_exe(), "train", cfg, "-o", (dir / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Process p(args);
    EXPECT_EQ(p.wait(300s), 0) << p.output();
    const Table t = read_csv(dir / out / "metrics.csv");
    std::vector<std::string> r;
    for (std::size_t i = 1; i < t.size(); ++i) r.push_back(t[i][static_cast<std::size_t>(column(t, "mean_reward"))]);
    return r;
  };
  const auto config = rewards({}, "config"), same = rewards({"--seed", "3"}, "same"),
             other = rewards({"--seed", "4"}, "other");
  ASSERT_EQ(config.size(), 3u);
  EXPECT_EQ(same, config);
  EXPECT_NE(other, config);
  Process bad({scenebot_exe(), "train", cfg, "--seed", "-1", "-o", (dir / "bad").string()});
  EXPECT_NE(bad.wait(60s), 0);
  EXPECT_NE(bad.output().find("--seed"), std::string::npos) << bad.output();
  fs::remove_all(dir);
}

// `init_from` / --init-from: a run starts from another's networks, here into the Local layout
// (no root state); a file that is not a checkpoint is named with the field.
TEST(TrainCli, StartsFromAnotherRunsNetworks) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const std::string cfg = write_config(dir, *clip);
  Process source({scenebot_exe(), "train", cfg, "--iterations", "4"});
  ASSERT_EQ(source.wait(300s), 0) << source.output();
  const std::string from = (dir / "out" / "checkpoint.pt").string();
  Process local({scenebot_exe(), "train", cfg, "--iterations", "4", "--ablation", "local", "--init-from", from, "-o",
                 (dir / "local").string()});
  ASSERT_EQ(local.wait(300s), 0) << local.output();
  EXPECT_NE(local.output().find("starting from the networks of " + from), std::string::npos) << local.output();
  const auto policy = scenebot::control::Policy::from_safetensors(
      scenebot::control::SafeTensors::read((dir / "local" / "policy.safetensors").string()), "local");
  EXPECT_TRUE(policy.ablation().local);
  EXPECT_EQ(policy.obs_dim(), static_cast<int>(scenebot::control::Layout({.local = true}).dim()));
  // the normalizers keep the source's count; an input the source saw constant (the pelvis-on-terrain
  // label of a walk) restarts at spread 1, where re-estimating it would leave 1e-4 (a label turning
  // on would read 10)
  const auto source_policy = scenebot::control::Policy::from_safetensors(
      scenebot::control::SafeTensors::read((dir / "out" / "policy.safetensors").string()), "source");
  namespace contact = scenebot::control::contact;
  const std::size_t pelvis_label = contact::label_index(contact::kPelvis, contact::kTerrain);
  const auto column = [&](const scenebot::control::Policy& p) {
    return p.layout().offset(scenebot::control::Segment::kContactLabels) + pelvis_label;
  };
  EXPECT_LT(source_policy.stddev()[column(source_policy)], 1e-3f);
  EXPECT_GT(policy.stddev()[column(policy)], 0.3f);
  EXPECT_LT(policy.stddev()[column(policy)], 1.01f);
  // resuming the local run takes its own checkpoint, not the source again
  Process resumed({scenebot_exe(), "train", cfg, "--iterations", "8", "--ablation", "local", "--init-from", from, "-o",
                   (dir / "local").string()});
  ASSERT_EQ(resumed.wait(300s), 0) << resumed.output();
  EXPECT_NE(resumed.output().find("at iteration 4"), std::string::npos) << resumed.output();
  EXPECT_EQ(resumed.output().find("starting from the networks"), std::string::npos) << resumed.output();

  { std::ofstream(dir / "junk.pt") << "not a checkpoint"; }
  Process junk(
      {scenebot_exe(), "train", cfg, "--init-from", (dir / "junk.pt").string(), "-o", (dir / "junk").string()});
  EXPECT_NE(junk.wait(60s), 0);
  EXPECT_NE(
      junk.output().find("field 'init_from': " + (dir / "junk.pt").string() + ": not a usable SceneBot checkpoint"),
      std::string::npos)
      << junk.output();
  fs::remove_all(dir);
}

// `init_actor_from`: over init_from's checkpoint (iteration 8), the actor of an earlier snapshot
// (iteration 4): one iteration later the run's actor is near that snapshot's, not the checkpoint's
// (Ppo.AnImportedActorIsTheExportedOne checks the copy itself); without init_from it is refused by
// name.
TEST(TrainCli, StartsFromAnEarlierSnapshotsActorOverTheLastCheckpoint) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  const std::string cfg = write_config(dir, *clip);
  Process first({scenebot_exe(), "train", cfg, "--iterations", "4"});
  ASSERT_EQ(first.wait(300s), 0) << first.output();
  fs::copy_file(dir / "out" / "policy.safetensors", dir / "snapshot4.safetensors");
  Process more({scenebot_exe(), "train", cfg, "--iterations", "8"});
  ASSERT_EQ(more.wait(300s), 0) << more.output();
  std::string text;
  {
    std::ifstream in(cfg);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  text.replace(text.find("output: out"), 11, "output: again");
  const std::string again = (dir / "again.yaml").string();
  std::ofstream(again) << "init_from: out/checkpoint.pt\ninit_actor_from: snapshot4.safetensors\n" << text;
  Process run({scenebot_exe(), "train", again, "--iterations", "1"});
  ASSERT_EQ(run.wait(300s), 0) << run.output();
  EXPECT_NE(
      run.output().find("with the actor and observation normalizer of " + (dir / "snapshot4.safetensors").string()),
      std::string::npos)
      << run.output();
  const auto load = [](const fs::path& p) {
    return scenebot::control::Policy::from_safetensors(scenebot::control::SafeTensors::read(p.string()), p.string());
  };
  const auto snapshot = load(dir / "snapshot4.safetensors"), last = load(dir / "out" / "policy.safetensors"),
             started = load(dir / "again" / "policy.safetensors");
  const auto distance = [](const scenebot::control::Policy& a, const scenebot::control::Policy& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.actor().layers().size(); ++i)
      d += (a.actor().layers()[i].weight - b.actor().layers()[i].weight).squaredNorm();
    return std::sqrt(d);
  };
  std::printf("actor distance to the snapshot %.2e, to the last checkpoint's %.2e (snapshot to last %.2e)\n",
              distance(started, snapshot), distance(started, last), distance(snapshot, last));
  EXPECT_GT(distance(snapshot, last), 1e-3);
  EXPECT_LT(distance(started, snapshot), 0.5 * distance(started, last));

  std::ofstream(dir / "alone.yaml") << "init_actor_from: snapshot4.safetensors\n" << text;
  Process alone({scenebot_exe(), "train", (dir / "alone.yaml").string()});
  EXPECT_EQ(alone.wait(60s), 2);
  EXPECT_NE(alone.output().find("alone.yaml:1: field 'init_actor_from': needs init_from"), std::string::npos)
      << alone.output();
  fs::remove_all(dir);
}

// Distillation (DAgger): a small student from scratch learns the committed standing policy's
// actions on the states it visits itself: the loss it reports (squared error to the teacher's
// actions) falls to a fraction, and so it does for a student without the root state (the local
// ablation) from the same teacher; a teacher of another observation layout, or a clip without one,
// is refused by name.
TEST(TrainCli, AStudentLearnsItsTeachersActions) {
  const fs::path dir = temp_dir();
  const std::string teacher = std::string(SCENEBOT_SOURCE_DIR) + "/trainer/policies/stand/policy.safetensors";
  const std::string stand = std::string(SCENEBOT_SOURCE_DIR) + "/deploy/motions/stand.csv";
  const auto config = [&](const std::string& name, const std::string& env, const std::string& teacher_field) {
    const fs::path path = dir / name;
    std::ofstream(path) << "seed: 2\niterations: 16\ndistill_iterations: 16\noutput: " << name
                        << ".out\ncheckpoint_every: 8\nenvs: 8\nthreads: 2\nsteps_per_env: 16\n"
                        << "ppo: {hidden: [64, 64], epochs: 3, minibatches: 2, init_noise_std: 0.2, "
                           "learning_rate: 3.0e-3, torch_threads: 1}\n"
                        << "env: {" << env << "}\nmotions:\n  - {motion: " << stand << ", fps: 30" << teacher_field
                        << "}\n";
    return path.string();
  };
  const std::string good = config("good.yaml", "layout_version: 2", ", teacher: " + teacher);
  Process p({scenebot_exe(), "train", good});
  ASSERT_EQ(p.wait(600s), 0) << p.output();
  EXPECT_NE(p.output().find("teacher " + teacher), std::string::npos) << p.output();
  const Table t = read_csv(dir / "good.yaml.out" / "metrics.csv");
  ASSERT_EQ(t.size(), 17u);
  const int loss = column(t, "surrogate");
  double first = 0, last = 0;
  for (int i = 1; i <= 3; ++i) first += std::stod(t[static_cast<std::size_t>(i)][static_cast<std::size_t>(loss)]) / 3;
  for (int i = 14; i <= 16; ++i) last += std::stod(t[static_cast<std::size_t>(i)][static_cast<std::size_t>(loss)]) / 3;
  std::printf("squared error to the teacher's actions: iterations 0-2 %.3f, 13-15 %.3f\n", first, last);
  EXPECT_GT(first, 0.5);
  EXPECT_LT(last, 0.3 * first);

  // an ablated student (no root state) distils from the same teacher, which reads the unablated
  // observation (the ablation study's students learn from the full students' experts)
  Process local(
      {scenebot_exe(), "train", config("local.yaml", "layout_version: 2, local: true", ", teacher: " + teacher)});
  ASSERT_EQ(local.wait(600s), 0) << local.output();
  const Table lt = read_csv(dir / "local.yaml.out" / "metrics.csv");
  ASSERT_EQ(lt.size(), 17u);
  double local_first = 0, local_last = 0;
  for (int i = 1; i <= 3; ++i)
    local_first += std::stod(lt[static_cast<std::size_t>(i)][static_cast<std::size_t>(loss)]) / 3;
  for (int i = 14; i <= 16; ++i)
    local_last += std::stod(lt[static_cast<std::size_t>(i)][static_cast<std::size_t>(loss)]) / 3;
  std::printf("local student: squared error to the teacher's actions: iterations 0-2 %.3f, 13-15 %.3f\n", local_first,
              local_last);
  EXPECT_LT(local_last, 0.3 * local_first);

  Process other({scenebot_exe(), "train", config("other.yaml", "layout_version: 3", ", teacher: " + teacher)});
  EXPECT_NE(other.wait(120s), 0);
  EXPECT_NE(other.output().find(teacher + " (teacher of clip 'stand'): trained with another action rule or layout"),
            std::string::npos)
      << other.output();
  Process none({scenebot_exe(), "train", config("none.yaml", "layout_version: 2", "")});
  EXPECT_NE(none.wait(60s), 0);
  EXPECT_NE(none.output().find("field 'motions[0].teacher': missing"), std::string::npos) << none.output();
  fs::remove_all(dir);
}

// The committed standing run (layout 2, iteration 400) resumed by this build (layout 3): its
// networks carried over by segment, its iterations and metrics go on, and what it exports is a
// layout-3 policy; the committed layout-2 policy file still loads and plays on its own table.
TEST(TrainCli, ResumesACommittedRunAcrossALayoutBump) {
  const fs::path source = fs::path(SCENEBOT_SOURCE_DIR) / "trainer/policies/stand";
  const auto committed = scenebot::control::Policy::load((source / "policy.safetensors").string());
  ASSERT_EQ(committed.layout().version(), 2) << "the committed stand run was retrained: pick another layout-2 run";
  const fs::path dir = temp_dir(), out = dir / "out";
  fs::create_directories(out);
  fs::copy_file(source / "checkpoint.pt", out / "checkpoint.pt");
  fs::copy_file(source / "metrics.csv", out / "metrics.csv");
  Process run({scenebot_exe(), "train", (fs::path(SCENEBOT_SOURCE_DIR) / "trainer/configs/stand.yaml").string(), "-o",
               out.string(), "--iterations", "402"});
  ASSERT_EQ(run.wait(300s), 0) << run.output();
  EXPECT_NE(run.output().find("resumed from " + (out / "checkpoint.pt").string() + " at iteration 400"),
            std::string::npos)
      << run.output();
  // the committed standing run predates the critic's object block too (54 -> 64 privileged inputs)
  EXPECT_NE(run.output().find("observation layout 2 -> 3, the critic's privileged inputs 54 -> 64: networks carried "
                              "over by segment"),
            std::string::npos)
      << run.output();
  const auto policy = scenebot::control::Policy::load((out / "policy.safetensors").string());
  EXPECT_EQ(policy.layout().version(), 3);
  EXPECT_EQ(policy.obs_dim(), static_cast<int>(scenebot::control::Layout({}).dim()));
  EXPECT_EQ(policy.metadata().at("iteration"), "401");
  const Table t = read_csv(out / "metrics.csv");
  ASSERT_EQ(t.size(), 1u + 402u);  // the header, 400 rows kept, 2 new
  EXPECT_EQ(t.back()[0], "401");
  // resumed again: now on its own layout, nothing carried over
  Process again({scenebot_exe(), "train", (fs::path(SCENEBOT_SOURCE_DIR) / "trainer/configs/stand.yaml").string(), "-o",
                 out.string(), "--iterations", "403"});
  ASSERT_EQ(again.wait(300s), 0) << again.output();
  EXPECT_NE(again.output().find("at iteration 402"), std::string::npos) << again.output();
  EXPECT_EQ(again.output().find("carried over"), std::string::npos) << again.output();
  fs::remove_all(dir);
}

TEST(TrainCli, BadConfigAndCheckpointAreNamed) {
  const auto clip = walk_clip();
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  {
    std::ofstream out(dir / "bad.yaml");
    out << "seed: 1\nppo:\n  learning_rate: -1\nmotions:\n  - {motion: " << *clip << ", fps: 30}\n";
  }
  Process bad({scenebot_exe(), "train", (dir / "bad.yaml").string()});
  EXPECT_EQ(bad.wait(60s), 2);
  EXPECT_NE(bad.output().find("bad.yaml:3: field 'ppo.learning_rate': must be > 0"), std::string::npos) << bad.output();
  {
    std::ofstream out(dir / "typo.yaml");
    out << "seed: 1\nenvz: 4\nmotions:\n  - {motion: " << *clip << "}\n";
  }
  Process typo({scenebot_exe(), "train", (dir / "typo.yaml").string()});
  EXPECT_EQ(typo.wait(60s), 2);
  EXPECT_NE(typo.output().find("typo.yaml:2: unknown field 'envz'"), std::string::npos) << typo.output();
  {
    std::ofstream out(dir / "assist.yaml");
    out << "seed: 1\nenv:\n  root_assist:\n    scale: 1\n    from_iteration: 50\n    until_iteration: 50\nmotions:\n  "
           "- {motion: "
        << *clip << "}\n";
  }
  {
    std::ofstream out(dir / "eval.yaml");
    out << "seed: 1\ncheckpoint_every: 10\neval_every: 15\nmotions:\n  - {motion: " << *clip << "}\n";
  }
  Process eval({scenebot_exe(), "train", (dir / "eval.yaml").string()});
  EXPECT_EQ(eval.wait(60s), 2);
  EXPECT_NE(eval.output().find("eval.yaml:3: field 'eval_every': must be a multiple of checkpoint_every (10)"),
            std::string::npos)
      << eval.output();
  Process assist({scenebot_exe(), "train", (dir / "assist.yaml").string()});
  EXPECT_EQ(assist.wait(60s), 2);
  EXPECT_NE(assist.output().find("assist.yaml:4: field 'env.root_assist.until_iteration': must exceed from_iteration"),
            std::string::npos)
      << assist.output();

  {
    std::ofstream out(dir / "init.yaml");
    out << "seed: 1\ninit_from: nowhere/checkpoint.pt\nmotions:\n  - {motion: " << *clip << "}\n";
  }
  Process init({scenebot_exe(), "train", (dir / "init.yaml").string()});
  EXPECT_EQ(init.wait(60s), 2);
  EXPECT_NE(init.output().find("init.yaml:2: field 'init_from': no such file"), std::string::npos) << init.output();

  // a checkpoint that is not one: refused by name, and left as it was
  const std::string cfg = write_config(dir, *clip);
  fs::create_directories(dir / "out");
  { std::ofstream(dir / "out" / "checkpoint.pt") << "not a checkpoint"; }
  Process corrupt({scenebot_exe(), "train", cfg, "--iterations", "2"});
  EXPECT_NE(corrupt.wait(120s), 0);
  EXPECT_NE(corrupt.output().find("checkpoint.pt: not a usable SceneBot checkpoint"), std::string::npos)
      << corrupt.output();
  std::ifstream in(dir / "out" / "checkpoint.pt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "not a checkpoint");
  fs::remove_all(dir);
}

// The behaviour-cloning warm start (issue #19 item 4): `scenebot mpc --demos` records the standing
// clip under the MPC twice with noise on the executed actions; a run with `demonstrations:` clones
// them before its first iteration (the squared error to the expert's actions falls tenfold) and its
// first evaluation stands to the clip's end, where the same run without them falls (a fresh
// network's offsets tip the G1 over in under a second). Kept in every update, they stay in a
// resumed run too. Demonstrations of another observation layout are refused, naming the file;
// a list of files is one batch.
TEST(TrainCli, DemonstrationsWarmStartAPolicyThatStands) {
  const fs::path dir = temp_dir();
  const std::string stand = std::string(SCENEBOT_SOURCE_DIR) + "/deploy/motions/stand.csv";
  const std::string demos = (dir / "demos.npz").string();
  const auto config = [&](const std::string& name, const std::string& top, const std::string& env) {
    const fs::path path = dir / name;
    std::ofstream(path) << "seed: 2\niterations: 1\noutput: " << name << ".out\ncheckpoint_every: 1\neval_every: 1\n"
                        << "envs: 4\nthreads: 2\nsteps_per_env: 8\ndemonstration_epochs: 30\n"
                        << top << "ppo: {hidden: [64, 64], init_noise_std: 0.2, torch_threads: 1}\n"
                        << "env: {action_rule: reference_offset" << env << "}\n"
                        << "motions:\n  - {name: stand, motion: " << stand << ", fps: 30}\n";
    return path.string();
  };
  Process record({scenebot_exe(), "mpc", config("record.yaml", "", ""), "--rollouts", "4", "--horizon", "0.2",
                  "--demos", demos, "--demo-runs", "2"});
  ASSERT_EQ(record.wait(300s), 0) << record.output();
  EXPECT_NE(record.output().find("wrote " + demos + ": 2 demonstration(s), 296 steps, noise 0.10"), std::string::npos)
      << record.output();

  Process warm({scenebot_exe(), "train", config("warm.yaml", "demonstrations: " + demos + "\n", "")});
  ASSERT_EQ(warm.wait(300s), 0) << warm.output();
  const std::string out = warm.output();
  EXPECT_NE(out.find("demonstrations: 2 run(s), 296 steps from " + demos), std::string::npos) << out;
  double before = 0, after = 0;
  const auto at = out.find("squared action error to the expert ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "squared action error to the expert %lf -> %lf", &before, &after), 2);
  std::printf("cloning: squared action error %.4f -> %.4f\n", before, after);
  EXPECT_LT(after, 0.1 * before);
  EXPECT_NE(out.find("  stand: 2.96 of 2.96 s"), std::string::npos) << out;

  Process cold({scenebot_exe(), "train", config("cold.yaml", "", "")});
  ASSERT_EQ(cold.wait(300s), 0) << cold.output();
  const auto line = cold.output().find("  stand: ");
  ASSERT_NE(line, std::string::npos) << cold.output();
  double survived = 0;
  ASSERT_EQ(std::sscanf(cold.output().c_str() + line, "  stand: %lf", &survived), 1);
  std::printf("without the demonstrations the first evaluation stands %.2f of 2.96 s\n", survived);
  EXPECT_LT(survived, 2.0);

  // kept in every update (DAPG's term), on the fresh start and again on resuming, where the
  // warm start is not repeated; the error to them is in the metrics
  const std::string kept = config("kept.yaml", "demonstrations: " + demos + "\ndemonstration_weight: 0.5\n", "");
  Process first({scenebot_exe(), "train", kept});
  ASSERT_EQ(first.wait(300s), 0) << first.output();
  EXPECT_NE(first.output().find("demonstrations kept in every update, weight 0.5"), std::string::npos)
      << first.output();
  Process resumed({scenebot_exe(), "train", kept, "--iterations", "2"});
  ASSERT_EQ(resumed.wait(300s), 0) << resumed.output();
  EXPECT_NE(resumed.output().find("demonstrations kept in every update, weight 0.5"), std::string::npos)
      << resumed.output();
  EXPECT_EQ(resumed.output().find("behaviour cloning"), std::string::npos) << resumed.output();
  const Table t = read_csv(dir / "kept.yaml.out" / "metrics.csv");
  ASSERT_EQ(t.size(), 3u);
  const auto error = static_cast<std::size_t>(column(t, "demonstration_error"));
  for (std::size_t row = 1; row <= 2; ++row) {
    EXPECT_GT(std::stod(t[row][error]), 0.0) << "iteration " << row - 1;
    EXPECT_LT(std::stod(t[row][error]), 0.1 * before) << "iteration " << row - 1;
  }
  Process unkept({scenebot_exe(), "train", config("unkept.yaml", "demonstration_weight: 0.5\n", "")});
  EXPECT_NE(unkept.wait(120s), 0);
  EXPECT_NE(unkept.output().find("field 'demonstration_weight': needs a 'demonstrations' file"), std::string::npos)
      << unkept.output();

  Process other(
      {scenebot_exe(), "train", config("other.yaml", "demonstrations: " + demos + "\n", ", layout_version: 2")});
  EXPECT_NE(other.wait(120s), 0);
  EXPECT_NE(other.output().find(demos + ": clip 'stand' was recorded with"), std::string::npos) << other.output();

  // several files are one batch (an anchor beside a teacher's runs); a missing one is named by its place
  Process both({scenebot_exe(), "train", config("both.yaml", "demonstrations: [" + demos + ", " + demos + "]\n", "")});
  ASSERT_EQ(both.wait(300s), 0) << both.output();
  EXPECT_NE(both.output().find("demonstrations: 4 run(s), 592 steps from " + demos + ", " + demos), std::string::npos)
      << both.output();
  Process missing(
      {scenebot_exe(), "train", config("missing.yaml", "demonstrations: [" + demos + ", nowhere.npz]\n", "")});
  EXPECT_NE(missing.wait(120s), 0);
  EXPECT_NE(missing.output().find("field 'demonstrations[1]': no such file"), std::string::npos) << missing.output();
  fs::remove_all(dir);
}
