#pragma once
// Sim-to-sim evaluation (`scenebot eval`): a policy on a suite of sequences in four categories
// (free, terrain, object, sit), each in its reconstructed scene, with the paper's metrics (its
// appendix): joint error (rad), root position error (m), root orientation error (rad), success.
//
//   success  free     no fall
//            terrain  no fall and the root height error stays under 0.2 m
//            object   no fall and the object held from grasp to release (the magic force let go,
//                     then the object stayed within 0.2 m of its trajectory to the grasp's end)
//            sit      no fall and the pelvis touches the seat while its label asks for it
//
// A suite file (YAML; paths relative to it, "data:" = the shared data folder):
//
//   env: {fall_height_error_m: 0.25}       # the training config's env fields (optional)
//   sequences:
//     - {category: free, motion: data:g1_lafan1_csv/walk1_subject1.csv, fps: 30, end_s: 12}
//     - {category: terrain, reconstruct: true, motion: data:holosoma/climb/.../joints.npy, fps: 120}
//     - {category: object, dir: scenes/carry}          # a `scenebot reconstruct` folder
//     - {category: sit, generate: sit, seat_height_m: 0.45}
//
// `reconstruct: true` runs the hindsight scene reconstruction on the motion (retargeting a human
// one first) before the evaluation; `generate: sit` makes a sitting clip on the G1 (stand, sit
// down, sit, stand up, with the feet planted) and reconstructs its seat. Both go into the
// evaluation's work folder.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "scenebot/control/policy.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/play.hpp"
#include "scenebot/rl/rollout.hpp"

namespace scenebot::rl {

enum class Category : int { kFree = 0, kTerrain, kObject, kSit };
inline constexpr int kNumCategories = 4;
const char* category_name(Category c);

struct EvalSequence {
  Category category = Category::kFree;
  ClipConfig clip;
};

struct EvalSuite {
  std::string source;
  EnvConfig env{};
  std::vector<EvalSequence> sequences;
};

/// Throws config::ConfigError naming the file, line and field.
EvalSuite load_eval_suite(const std::string& path);

struct EvalClip {
  Category category = Category::kFree;
  Clip clip;
};

/// Runs the reconstructions and generations of the suite into `work_dir` (scenes/<name>/) and
/// loads every sequence. `log` gets one line per prepared scene.
std::vector<EvalClip> prepare_suite(const EvalSuite& suite, const std::string& work_dir,
                                    const std::function<void(const std::string&)>& log = {});

struct SequenceResult {
  std::string name;
  Category category = Category::kFree;
  bool success = false;  ///< of the deterministic run (`play`)
  PlayResult play;
  /// Robustness trials (Trials): runs from perturbed starts, and how many of them succeeded.
  int trials = 0, trial_successes = 0;
};

/// Robustness trials: each sequence played `count` more times after its deterministic run, trial
/// k (1..count) from a start perturbed by Perturbation{start_noise, seed + k - 1}. One
/// deterministic run judges a knife's edge that floating-point differences tip; a rate over
/// perturbed starts does not.
struct Trials {
  int count = 0;
  double start_noise = 0.5;  ///< share of the training's start-noise ranges
  std::uint64_t seed = 1;
};

/// The success rule of the sequence's category (above).
bool success(Category category, const PlayResult& r);

/// One row of the table: a method (a policy and its test-time switches) over the suite.
struct MethodResult {
  std::string method;
  std::vector<SequenceResult> sequences;
  struct Cell {
    int sequences = 0, successes = 0;                                                       ///< the deterministic runs
    double joint_error_rad = 0, root_position_error_m = 0, root_orientation_error_rad = 0;  ///< their means
    int trials = 0, trial_successes = 0;  ///< the perturbed runs (Trials)
    double success_rate() const { return sequences ? static_cast<double>(successes) / sequences : 0.0; }
    double trial_success_rate() const { return trials ? static_cast<double>(trial_successes) / trials : 0.0; }
  };
  std::array<Cell, kNumCategories> cells{};
  void add(SequenceResult r);
};

/// Plays one clip with a controller (a policy, the MPC) and scores it: what evaluate() tabulates;
/// `start` is the deterministic run's (none) or a trial's perturbation.
using Player = std::function<PlayResult(const Clip& clip, const Perturbation& start)>;
/// `player` on every clip, each scored by its category's success rule, and under `trials`.
/// `progress` is called after each sequence.
MethodResult evaluate(const std::string& method, const Player& player, const std::vector<EvalClip>& clips,
                      const std::function<void(const SequenceResult&)>& progress = {}, const Trials& trials = {});
/// `policy` on every clip, with `env` (its ablation switches included: the policy's layout must
/// match).
MethodResult evaluate(const std::string& method, const control::Policy& policy, const std::vector<EvalClip>& clips,
                      const EnvConfig& env, const std::function<void(const SequenceResult&)>& progress = {},
                      const Trials& trials = {});

/// The paper's Table 3 ("Ours"), per category: success, root position error (m), joint error (rad).
struct PaperFigures {
  double success, root_position_error_m, joint_error_rad;
};
inline constexpr std::array<PaperFigures, kNumCategories> kPaperOurs{
    {{1.00, 0.089, 0.098}, {1.00, 0.147, 0.141}, {0.95, 0.122, 0.184}, {1.00, 0.070, 0.134}}};

/// The table in the paper's layout: a row per method, per category success / E_root / E_ori /
/// E_joint; categories without sequences are "-". With `paper`, the paper's row comes first. A
/// cell with trials shows their rate after the deterministic one: "50 % (1/2), 35 % (7/20) perturbed".
std::string table_markdown(const std::vector<MethodResult>& methods, bool paper = true);
/// One row per method and category, and one per sequence (kind "sequence"); the last two columns
/// the trials and their success rate (empty without trials).
std::string table_csv(const std::vector<MethodResult>& methods);
/// A radar plot: one axis per (category, metric) shown, scored so that outward is better
/// (success as is, errors as 1 - min(err / worst, 1) with fixed worst values); one polygon per
/// method.
core::Image radar_plot(const std::vector<MethodResult>& methods, const std::string& title);

/// What the HTML report shows beside the results.
struct ReportInputs {
  std::string title = "SceneBot sim-to-sim evaluation", subtitle;
  std::string radar_png;                      ///< radar_plot()'s file; empty or absent: left out
  std::map<std::string, std::string> videos;  ///< sequence name -> MP4 (scenebot render's, with the ghost)
  std::string plot_dir;                       ///< where the per-sequence plots go (empty: no plots)
};
/// One self-contained HTML page (every image and video inlined as a data URI): the table beside
/// the paper's row, the radar, every method's outcome per sequence, and per sequence of the first
/// method its figures, a plot of root and joint error over time and its video. Absent files are
/// left out (a skipped render); throws std::runtime_error when one that exists cannot be read.
std::string report_html(const std::vector<MethodResult>& methods, const ReportInputs& inputs);
/// An evaluation's files in `dir`, each written atomically: table.md, table.csv, radar.png (titled
/// `inputs.title`) and report.html (its radar that file, its plots in dir/plots).
void write_evaluation(const std::vector<MethodResult>& methods, const std::string& dir, ReportInputs inputs);

}  // namespace scenebot::rl
