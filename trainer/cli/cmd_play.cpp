// `scenebot play POLICY CONFIG`: the trained policy on the config's clips in MuJoCo, without
// exploration noise, from each clip's first frame: survival and tracking errors, and a plot.
// `scenebot mpc CONFIG`: the same clips and scores under the sampling MPC (sim::TrackingMpc), no
// policy at all: whether a clip can be tracked in its scene.
#include <unistd.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/core/progress.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/play.hpp"
#include "scenebot/robot/g1.hpp"

namespace {

struct PlayArgs {
  std::string policy, config, plot, trace, only;
  std::vector<double> move{0, 0};
  double turn_deg = 0, from_s = 0;
  bool joints = false;
};

// Where the clips that build their scene (reconstruct:, generate:) put it while they play: a
// scratch folder removed at the end.
std::filesystem::path scene_scratch() {
  return std::filesystem::temp_directory_path() / ("scenebot_play_" + std::to_string(::getpid()) + "_scenes");
}

// The config's clips, only the one named when `only` is set; scenes built in `scratch`.
std::vector<scenebot::rl::Clip> selected_clips(const scenebot::rl::TrainConfig& c, const std::string& config,
                                               const std::string& only, const scenebot::cli::ScratchFolder& scratch) {
  auto clips = scenebot::rl::load_clips(c, scratch.dir().string());
  if (!only.empty()) {
    std::erase_if(clips, [&](const scenebot::rl::Clip& clip) { return clip.name != only; });
    if (clips.empty()) throw std::invalid_argument(config + ": no clip named '" + only + "'");
  }
  return clips;
}

constexpr const char* kTableHeader =
    "| clip | survived | ended by | body error | joint error | legs / waist / arms / wrists | root error (max) | "
    "reward/step | contacts |\n"
    "|---|---|---|---|---|---|---|---|---|\n";

}  // namespace

namespace scenebot::cli {

std::string contacts_summary(const rl::PlayResult& r) {
  if (std::isnan(r.contact_accuracy)) return "-";
  std::string out = std::to_string(static_cast<int>(std::lround(100 * r.contact_accuracy))) + " % of labelled";
  if (r.wants_seat) out += r.seat_touched ? ", seat touched" : ", seat not touched";
  if (r.has_object) out += r.object_held ? ", object held" : ", object not held";
  return out;
}

}  // namespace scenebot::cli

namespace {

void print_row(const scenebot::rl::PlayResult& r) {
  const auto g = scenebot::rl::joint_group_errors(r);
  std::printf(
      "| %s | %.2f of %.2f s | %s | %.1f cm | %.3f rad | %.3f / %.3f / %.3f / %.3f | %.1f cm (%.1f) | %.3f | %s |\n",
      r.clip.c_str(), r.survived_s, r.duration_s, r.ended_by.c_str(), 100 * r.body_error_m, r.joint_error_rad, g[0],
      g[1], g[2], g[3], 100 * r.root_error_m, 100 * r.max_root_error_m, r.mean_reward,
      scenebot::cli::contacts_summary(r).c_str());
}

// Every joint's mean error, largest first: which joints a policy lets go.
void print_joints(const scenebot::rl::PlayResult& r) {
  std::vector<std::size_t> order(scenebot::robot::g1::kNumJoints);
  for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::ranges::sort(order, [&](std::size_t x, std::size_t y) {
    return r.joint_error_per_joint_rad[x] > r.joint_error_per_joint_rad[y];
  });
  std::printf("  %s, mean joint error (rad):", r.clip.c_str());
  for (std::size_t j : order)
    std::printf(" %s %.3f", scenebot::robot::g1::kJoints[j].name.data(), r.joint_error_per_joint_rad[j]);
  std::printf("\n");
}

// A file written after the run (--plot, --trace): its folder must be there before the run starts.
std::string folder_exists(std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  return dir.empty() || std::filesystem::is_directory(dir) ? std::string() : "no folder " + dir.string();
}

constexpr const char* kTraceHelp =
    "CSV of every step of the first clip: each key link's position and its reference's (world frame), "
    "labels, contacts and contact forces";

void write_trace(const scenebot::rl::LinkTrace& trace, const std::string& path) {
  trace.write_csv(path);
  std::printf("wrote %s (%zu steps)\n", path.c_str(), trace.rows().size());
}

void write_plot(const scenebot::rl::PlayResult& r, const std::string& title, const std::string& path) {
  std::vector<double> err(r.body_error_per_step_m);
  for (double& v : err) v *= 10;  // dm, to share the axis with the heights
  scenebot::core::write_png(scenebot::core::plot_curves(r.time_s,
                                                        {{"pelvis height (m)", r.pelvis_height_m},
                                                         {"reference pelvis height (m)", r.reference_height_m},
                                                         {"body position error (dm)", err}},
                                                        title, "time (s)", ""),
                            path);
  std::printf("wrote %s\n", path.c_str());
}

int run_play(const PlayArgs& a) {
  scenebot::rl::TrainConfig c = scenebot::rl::load_train_config(a.config);
  const scenebot::control::Policy policy = scenebot::control::Policy::load(a.policy);
  const bool moved = a.move[0] != 0 || a.move[1] != 0 || a.turn_deg != 0;
  for (scenebot::rl::ClipConfig& clip : c.motions) {  // a clip that builds its scene builds it moved
    if (!moved) break;
    if (clip.scene != "flat" && !clip.reconstruct) {
      throw std::invalid_argument(a.config + ": clip '" + clip.name +
                                  "': --move/--turn need a flat-ground, reconstructed or generated clip (a given "
                                  "scene would have to move too)");
    }
    clip.move_m = {a.move[0], a.move[1]};
    clip.turn_deg = a.turn_deg;
  }
  const scenebot::cli::ScratchFolder scratch(scene_scratch());
  auto clips = selected_clips(c, a.config, a.only, scratch);
  if (moved)
    std::printf("every clip moved by (%.2f, %.2f) m and turned %.1f deg about z\n", a.move[0], a.move[1], a.turn_deg);
  std::printf("%s (iteration %s) on %zu clip(s) of %s\n", a.policy.c_str(),
              policy.metadata().count("iteration") ? policy.metadata().at("iteration").c_str() : "?", clips.size(),
              a.config.c_str());
  std::printf("%s", kTableHeader);
  int completed = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const int last = clips[i].motion.num_frames() - 2;
    const int start = static_cast<int>(std::lround(a.from_s * scenebot::control::kPolicyHz));
    if (start > last) {
      throw std::invalid_argument(clips[i].name + ": --from " + std::to_string(a.from_s) + " s is past its end (" +
                                  std::to_string(clips[i].motion.duration_s()) + " s)");
    }
    scenebot::rl::LinkTrace trace;
    const bool traced = !a.trace.empty() && i == 0;
    const auto r = scenebot::rl::play(clips[i], policy, c.env, start, traced ? trace.observer() : nullptr);
    completed += r.ended_by == "clip end";
    print_row(r);
    if (a.joints) print_joints(r);
    if (!a.plot.empty() && i == 0) write_plot(r, "Policy on " + r.clip, a.plot);
    if (traced) write_trace(trace, a.trace);
  }
  std::printf("%d of %zu clip(s) tracked to the end\n", completed, clips.size());
  return 0;
}

struct MpcArgs {
  std::string config, plot, trace, only, demos, demo_lead;
  double demo_noise = 0.1;
  int demo_runs = 1;
  std::vector<double> demo_lead_s;
  scenebot::sim::MpcOptions mpc;
};

// `scenebot mpc --demos`: each clip `demo_runs` times with noise injected, one npz of them all.
int record_demos(const MpcArgs& a, const scenebot::rl::TrainConfig& c, const std::vector<scenebot::rl::Clip>& clips) {
  std::vector<scenebot::rl::Demonstration> demos;
  std::size_t steps = 0;
  std::unique_ptr<scenebot::control::Policy> lead;
  if (!a.demo_lead.empty())
    lead = std::make_unique<scenebot::control::Policy>(scenebot::control::Policy::load(a.demo_lead));
  const std::vector<double> lead_s = lead ? a.demo_lead_s : std::vector<double>{0.0};
  for (const auto& clip : clips) {
    for (const double until_s : lead_s) {
      for (int k = 0; k < a.demo_runs; ++k) {
        scenebot::rl::Demonstration d;
        scenebot::core::ProgressBar bar("demo " + clip.name, clip.motion.num_frames() - 1);
        const auto r = scenebot::rl::record_mpc_demonstration(
            clip, a.mpc, c.env, a.demo_noise, a.mpc.seed + static_cast<std::uint64_t>(k), d,
            [&](int done, int) { bar.update(done); }, lead.get(), until_s);
        bar.finish();
        print_row(r);
        if (d.steps() == 0) {
          std::printf("  %s: the policy fell before %.2f s, nothing recorded\n", clip.name.c_str(), until_s);
          continue;
        }
        if (lead) std::printf("  the MPC from %.2f s: %zu steps\n", until_s, d.steps());
        steps += d.steps();
        demos.push_back(std::move(d));
      }
    }
  }
  if (demos.empty()) throw std::runtime_error(a.demos + ": no step recorded");
  scenebot::rl::write_demonstrations(demos, a.demos);
  std::printf("wrote %s: %zu demonstration(s), %zu steps, noise %.2f\n", a.demos.c_str(), demos.size(), steps,
              a.demo_noise);
  return 0;
}

int run_mpc(const MpcArgs& a) {
  const scenebot::rl::TrainConfig c = scenebot::rl::load_train_config(a.config);
  const scenebot::cli::ScratchFolder scratch(scene_scratch());
  const auto clips = selected_clips(c, a.config, a.only, scratch);
  const auto& o = a.mpc;
  std::printf(
      "sampling MPC: %d rollouts x %.2f s (%d knots, noise %.2f, temperature %.2f, feedback %.2f, balance %.2f%s), "
      "%d thread(s), seed %llu; %zu clip(s) of %s\n",
      o.rollouts, o.horizon_s, o.knots, o.noise, o.temperature, o.feedback, o.balance,
      o.prior ? ", over a prior policy" : "", o.threads, static_cast<unsigned long long>(o.seed), clips.size(),
      a.config.c_str());
  std::printf("%s", kTableHeader);
  if (!a.demos.empty()) return record_demos(a, c, clips);
  int completed = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    scenebot::sim::MpcStats stats;
    const auto start = std::chrono::steady_clock::now();
    scenebot::rl::LinkTrace trace;
    const bool traced = !a.trace.empty() && i == 0;
    const auto r =
        scenebot::cli::play_mpc_with_progress(clips[i], o, c.env, &stats, traced ? trace.observer() : nullptr);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    completed += r.ended_by == "clip end";
    print_row(r);
    std::printf(
        "  %ld replans, %.1f ms each, %.1fx slower than real time; best plan: shifted %ld, zero %ld, noisy %ld\n",
        stats.replans, 1000 * wall_s / static_cast<double>(std::max(1L, stats.replans)),
        wall_s / std::max(r.survived_s, 1e-9), stats.best_counts[0], stats.best_counts[1], stats.best_counts[2]);
    if (!a.plot.empty() && i == 0) write_plot(r, "MPC on " + r.clip, a.plot);
    if (traced) write_trace(trace, a.trace);
  }
  std::printf("%d of %zu clip(s) tracked to the end\n", completed, clips.size());
  return 0;
}

}  // namespace

namespace scenebot::cli {

rl::PlayResult play_mpc_with_progress(const rl::Clip& clip, const sim::MpcOptions& options, const rl::EnvConfig& env,
                                      sim::MpcStats* stats, const rl::StepObserver& observer) {
  core::ProgressBar bar("mpc " + clip.name, clip.motion.num_frames() - 1);
  auto r = rl::play_mpc(
      clip, options, env, 0, observer, [&](int done, int) { bar.update(done); }, stats);
  bar.finish();
  return r;
}

void add_mpc_options(CLI::App* cmd, sim::MpcOptions& o, const std::string& prefix) {
  cmd->add_option(prefix + "rollouts", o.rollouts, "candidate plans per replan")
      ->check(CLI::Range(2, 4096))
      ->capture_default_str();
  cmd->add_option(prefix + "horizon", o.horizon_s, "lookahead, s")->check(CLI::Range(0.02, 5.0))->capture_default_str();
  cmd->add_option(prefix + "knots", o.knots, "spline knots over the horizon")
      ->check(CLI::Range(2, 50))
      ->capture_default_str();
  cmd->add_option(prefix + "noise", o.noise, "std of the knots' perturbations (action units)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option(prefix + "temperature", o.temperature,
                  "0: the best plan (predictive sampling); > 0: MPPI's return-weighted mean")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option(prefix + "feedback", o.feedback,
                  "joint stiffness feedback in every rollout: 0 off, 1 Unitree's hold gains around the reference")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option(prefix + "balance", o.balance,
                  "centre-of-mass balance feedback on the ankles in every rollout (0 off, 1 StandController's gains)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option(prefix + "object-weight", o.object_weight,
                  "the carried box in every rollout's return: a rollout ends like a fall once the let-go object is "
                  "0.2 m off its path, and loses this much a step while the hands have not taken it (0 off)")
      ->check(CLI::Range(0.0, 1e3))
      ->capture_default_str();
  cmd->add_option(prefix + "height-weight", o.height_weight,
                  "the suite's terrain rule in every rollout's return: a rollout ends like a fall once the root is "
                  "0.2 m off the reference's height, and loses this much x error / 0.2 m a step before (0 off)")
      ->check(CLI::Range(0.0, 1e3))
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         prefix + "prior",
         [&o](const std::string& path) {
           try {
             o.prior = std::make_shared<const control::Policy>(control::Policy::load(path));
           } catch (const std::exception& e) {
             throw CLI::ValidationError(e.what());
           }
         },
         "a policy under the plans: each rollout adds its action, the plans are residuals over it (not "
         "training-free; lower --noise and --feedback 0 --balance 0 suit it)")
      ->check(CLI::ExistingFile);
  cmd->add_option(prefix + "threads", o.threads, "rollout threads")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option(prefix + "seed", o.seed, "noise seed")->capture_default_str();
}

void add_play_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlayArgs>();
  CLI::App* cmd =
      app.add_subcommand("play", "Run a trained policy on a training config's clips and report its tracking");
  cmd->add_option("policy", args->policy, "policy file (.safetensors, from scenebot train)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("config", args->config, "training config naming the clips")->required()->check(CLI::ExistingFile);
  cmd->add_option("--plot", args->plot, "PNG of pelvis height and body error over time (first clip)")
      ->check(CLI::Validator(folder_exists, "FILE"));
  cmd->add_option("--trace", args->trace, kTraceHelp)->check(CLI::Validator(folder_exists, "FILE"));
  cmd->add_option("--clip", args->only, "play only the clip of this name");
  cmd->add_option("--move", args->move,
                  "move every clip by X Y metres (an invariance check; a clip that builds its scene builds it moved)")
      ->expected(2);
  cmd->add_option("--turn", args->turn_deg, "turn every clip by this many degrees about z through the origin");
  cmd->add_flag("--joints", args->joints, "also print every joint's mean error, largest first");
  cmd->add_option("--from", args->from_s, "start this many seconds into each clip, on its reference state")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args, &exit_code] { exit_code = run_play(*args); });
}

void add_mpc_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MpcArgs>();
  CLI::App* cmd = app.add_subcommand(
      "mpc", "Track a training config's clips with the sampling MPC (no policy): can they be tracked?");
  cmd->add_option("config", args->config, "training config naming the clips")->required()->check(CLI::ExistingFile);
  cmd->add_option("--clip", args->only, "only the clip of this name");
  cmd->add_option("--plot", args->plot, "PNG of pelvis height and body error over time (first clip)")
      ->check(CLI::Validator(folder_exists, "FILE"));
  cmd->add_option("--trace", args->trace, kTraceHelp)->check(CLI::Validator(folder_exists, "FILE"));
  cmd->add_option("--demos", args->demos,
                  "record demonstrations instead (an npz for a training config's `demonstrations:`): every clip "
                  "under the MPC with noise on the executed actions, the clean plans as the expert's")
      ->check(CLI::Validator(folder_exists, "FILE"));
  cmd->add_option("--demo-noise", args->demo_noise, "std of the noise added to the executed actions (action units)")
      ->check(CLI::Range(0.0, 2.0))
      ->capture_default_str();
  cmd->add_option("--demo-runs", args->demo_runs, "runs per clip, each with its own noise seed (seed + k)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  auto* lead_s = cmd->add_option("--demo-lead-s", args->demo_lead_s,
                                 "with --demo-lead: the times (s) at which the MPC takes over, each its own runs")
                     ->check(CLI::NonNegativeNumber);
  cmd->add_option("--demo-lead", args->demo_lead,
                  "a policy that plays each clip first; the MPC takes over from the state it reached at each "
                  "--demo-lead-s and only its steps are recorded (DAgger's labels on the policy's own states)")
      ->check(CLI::ExistingFile)
      ->needs(lead_s)
      ->needs("--demos");
  lead_s->needs("--demo-lead");
  add_mpc_options(cmd, args->mpc, "--");
  cmd->callback([args, &exit_code] { exit_code = run_mpc(*args); });
}

}  // namespace scenebot::cli
