// `scenebot check MOTION|SCENE_DIR... [--train CONFIG] [--suite SUITE]`: can a body follow these
// references? Balance (the zero-moment point against the support) and the contact labels, per
// frame (scene/reference_check.hpp); a table, and a PNG per clip with -o. With --mpc, also
// whether the sampling MPC tracks each clip of --train/--suite to its end, no assist force: the
// data engine's feasibility column (a clip no controller tracks is a reference, scene or label defect).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "commands.hpp"
#include "scenebot/motion/label_track.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/eval.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/reference_check.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/tracking_mpc.hpp"

namespace {

namespace fs = std::filesystem;
namespace sc = scenebot::scene;

struct CheckArgs {
  std::vector<std::string> inputs;
  std::string train;
  std::string suite;
  std::string output;
  double input_fps = 0;
  bool mpc = false;
  scenebot::sim::MpcOptions mpc_options;
};

struct Checked {
  std::string name;
  sc::ReferenceCheck check;
  std::optional<scenebot::rl::Clip> clip;  ///< a training or suite clip: what the MPC plays
  scenebot::rl::EnvConfig env;             ///< its config's environment
  std::string mpc;                         ///< the MPC's outcome ("" where not run)
};

/// The MPC's outcome on a clip: "to the end" or where it fell, and the contacts it made.
std::string mpc_outcome(const Checked& c, const scenebot::sim::MpcOptions& o, int& tracked) {
  const scenebot::rl::PlayResult r = scenebot::cli::play_mpc_with_progress(*c.clip, o, c.env);
  const bool to_end = r.ended_by == "clip end";
  tracked += to_end;
  char head[96];
  if (to_end) {
    std::snprintf(head, sizeof head, "to the end");
  } else {
    std::snprintf(head, sizeof head, "%s at %.2f of %.2f s", r.ended_by.c_str(), r.survived_s, r.duration_s);
  }
  const std::string contacts = scenebot::cli::contacts_summary(r);
  return std::string(head) + (contacts == "-" ? "" : ", " + contacts);
}

/// A scene folder (scenebot reconstruct's: motion.csv, labels.csv, scene.xml) or a motion file.
Checked check_input(const mjModel* g1, const std::string& input, double input_fps) {
  if (fs::is_directory(input)) {
    const fs::path dir(input);
    for (const char* file : {"motion.csv", "scene.xml"}) {
      if (!fs::exists(dir / file)) throw std::runtime_error(input + ": not a scene folder (no " + file + ")");
    }
    const auto motion = scenebot::retarget::to_robot_motion(
        scenebot::retarget::load_motion((dir / "motion.csv").string(), "csv", 50), g1, 50);
    const auto labels = fs::exists(dir / "labels.csv")
                            ? scenebot::motion::read_labels_csv((dir / "labels.csv").string())
                            : scenebot::motion::LabelTrack{};
    sc::ReferenceCheck check =
        sc::check_reference(g1, motion, labels, sc::read_scene_geometry((dir / "scene.xml").string()));
    sc::check_collisions(scenebot::sim::load_model((dir / "scene.xml").string()).get(), motion, labels, check);
    return {dir.filename().string(), std::move(check), {}, {}, {}};
  }
  const auto motion =
      scenebot::retarget::to_robot_motion(scenebot::retarget::load_motion(input, "", input_fps), g1, 50);
  return {fs::path(input).stem().string(), sc::check_reference(g1, motion, {}, {}), {}, {}, {}};
}

int run_check(const CheckArgs& a) {
  if (a.inputs.empty() && a.train.empty() && a.suite.empty())
    throw std::invalid_argument("check: give a motion, a scene folder, --train or --suite");
  const auto g1 = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  std::vector<Checked> checked;
  for (const std::string& input : a.inputs) checked.push_back(check_input(g1.get(), input, a.input_fps));
  const fs::path work = a.output.empty() ? fs::temp_directory_path() / ("scenebot_check_" + std::to_string(::getpid()))
                                         : fs::path(a.output);
  // the scenes built for --train/--suite without -o go, also when a load throws
  const scenebot::cli::ScratchFolder scratch(a.output.empty() ? work : fs::path());
  if (!a.train.empty()) {
    const scenebot::rl::TrainConfig config = scenebot::rl::load_train_config(a.train);
    for (const auto* list : {&config.motions, &config.validation}) {
      for (auto& clip : scenebot::rl::load_clips(config, *list, list == &config.motions ? "motions" : "validation",
                                                 (work / "scenes").string())) {
        checked.push_back({clip.name, clip.check, std::move(clip), config.env, {}});  // in order: copies first
      }
    }
  }
  if (!a.suite.empty()) {
    const scenebot::rl::EvalSuite suite = scenebot::rl::load_eval_suite(a.suite);
    for (auto& s : scenebot::rl::prepare_suite(suite, work.string())) {
      checked.push_back({s.clip.name, s.clip.check, std::move(s.clip), suite.env, {}});
    }
  }
  int mpc_runs = 0, mpc_tracked = 0;
  if (a.mpc) {
    const auto& o = a.mpc_options;
    std::printf("the sampling MPC (%d rollouts x %.2f s, %d knots, no assist) on every clip of --train/--suite\n",
                o.rollouts, o.horizon_s, o.knots);
    for (Checked& c : checked) {
      if (!c.clip) continue;
      c.mpc = mpc_outcome(c, o, mpc_tracked);
      ++mpc_runs;
    }
  }
  int infeasible = 0;
  std::printf("%-28s %7s %8s %9s %7s %8s %9s  %-10s  %s\n", "clip", "frames", "outside", "worst (m)", "flight",
              "labels", "collision", "verdict", a.mpc ? "MPC" : "");
  for (const Checked& c : checked) {
    const sc::ReferenceCheck& r = c.check;
    infeasible += !r.feasible();
    std::printf("%-28s %7zu %8d %9.3f %7d %8d %9d  %-10s  %s\n", c.name.c_str(), r.frames.size(), r.frames_outside,
                r.worst_outside_m, r.frames_flight, r.frames_unreachable, r.frames_colliding,
                r.feasible() ? "feasible" : "INFEASIBLE",
                a.mpc ? (c.clip ? c.mpc.c_str() : "- (not a --train/--suite clip)") : "");
    for (const sc::Span& s : r.infeasible) std::printf("%-28s   %s\n", "", s.why.c_str());
    if (!a.output.empty()) {
      fs::create_directories(a.output);
      sc::write_check_plot(r, c.name, (fs::path(a.output) / (c.name + "_check.png")).string());
    }
  }
  std::printf("%zu clip(s): %zu feasible, %d infeasible\n", checked.size(),
              checked.size() - static_cast<std::size_t>(infeasible), infeasible);
  if (a.mpc) {
    std::printf(
        "the MPC tracked %d of %d to the end. Where neither passes, the check's lines name the defect: the reference "
        "(balance, flight) or the labels (out of reach); where the check passes and the MPC does not, the scene or "
        "the MPC's own limits\n",
        mpc_tracked, mpc_runs);
  }
  if (!a.output.empty()) std::printf("pictures: %s/<clip>_check.png\n", a.output.c_str());
  return infeasible > 0 ? 3 : 0;
}

}  // namespace

namespace scenebot::cli {

void add_check_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<CheckArgs>();
  auto* cmd = app.add_subcommand(
      "check",
      "Can a body follow these references? Per frame, the zero-moment point against the support polygon (feet on the "
      "floor or terrain, the pelvis on a seat, hands on terrain), whether each contact label's link reaches its "
      "surface, and whether the reference's pose goes through the terrain (MuJoCo's collision of every geom). "
      "Exit 0: all feasible, 3: some infeasible, 1: bad input");
  cmd->add_option("inputs", a->inputs,
                  "motions (BVH, .npy, .pt, G1 .csv or .npz: on flat ground) or scenebot reconstruct folders");
  cmd->add_option("--train", a->train, "also every clip of a training config (motions and validation)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--suite", a->suite, "also every sequence of an evaluation suite")->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "folder for a PNG per clip (and the scenes built for --train/--suite)");
  cmd->add_option("--input-fps", a->input_fps, "input frame rate (G1 CSV: 30, holosoma npy: 120, OMOMO: 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--mpc", a->mpc,
                "also track every clip of --train/--suite with the sampling MPC, no assist force (scenebot mpc): the "
                "feasibility column; 10-20x slower than real time on 2 cores");
  add_mpc_options(cmd, a->mpc_options, "--mpc-");
  cmd->callback([a, &exit_code] { exit_code = run_check(*a); });
}

}  // namespace scenebot::cli
