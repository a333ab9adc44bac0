// `scenebot eval --policy P --suite S`: the paper's sim-to-sim table (trainer/include/scenebot/rl/eval.hpp)
// for a policy and its ablations, as Markdown, CSV, a radar plot and one HTML report (with a ghost
// video per sequence under --videos).
#include <cstdio>
#include <filesystem>
#include <map>

#include "commands.hpp"
#include "eval_dds.hpp"
#include "rollout_video.hpp"
#include "scenebot/rl/eval.hpp"
#include "scenebot/sim/tracking_mpc.hpp"

namespace {

namespace fs = std::filesystem;
namespace rl = scenebot::rl;

struct EvalArgs {
  std::string policy, suite, out = "eval_out", method = "SceneBot (ours)";
  std::vector<std::string> ablations;  // NAME=POLICY
  bool zeroed_row = true;
  bool via_dds = false, videos = false, mpc = false;
  scenebot::sim::MpcOptions mpc_options;
  rl::Trials trials;
  std::string dds = "cyclonedds";
  int domain = 60;
};

constexpr const char* kMpcMethod = "MPC (simulation only)";

struct Method {
  std::string name, policy;
  rl::EnvConfig env;
};

int run_eval(const EvalArgs& a) {
  if (a.policy.empty() && !a.mpc) throw std::invalid_argument("eval: give --policy, --mpc or both");
  if (a.policy.empty() && !a.ablations.empty()) throw std::invalid_argument("eval: --ablation needs --policy");
  if (a.policy.empty() && (a.videos || a.via_dds))
    throw std::invalid_argument("eval: --videos and --via-dds play the policy: give --policy");
  if (a.trials.count > 0 && (a.policy.empty() || a.via_dds))
    throw std::invalid_argument("eval: --trials plays the policy in-process: give --policy, without --via-dds");
  const rl::EvalSuite suite = rl::load_eval_suite(a.suite);
  // every method, checked before any work: names, files, layouts
  std::vector<Method> methods;
  if (!a.policy.empty()) methods.push_back({a.method, a.policy, suite.env});
  if (a.zeroed_row && !a.policy.empty()) {
    Method m{a.method + ", labels zeroed at test time", a.policy, suite.env};
    m.env.ablation.no_labels = true;
    methods.push_back(m);
  }
  static const std::map<std::string, std::string> kAblations{
      {"no-label", "No label"}, {"no-foot-label", "No foot label"}, {"local", "Local"}};
  for (const std::string& spec : a.ablations) {
    const auto eq = spec.find('=');
    const std::string name = spec.substr(0, eq);
    if (eq == std::string::npos || !kAblations.count(name)) {
      throw std::invalid_argument("--ablation '" + spec +
                                  "': expected NAME=POLICY with NAME one of no-label, no-foot-label, local");
    }
    Method m{kAblations.at(name), spec.substr(eq + 1), suite.env};
    if (!fs::is_regular_file(m.policy))
      throw std::invalid_argument("--ablation " + name + ": no such policy file " + m.policy);
    rl::switch_on(m.env.ablation, name);
    // the row is the policy trained with that switch (a policy plays with its own file's switches)
    const scenebot::control::Ablation own = scenebot::control::Policy::load(m.policy).ablation();
    if (own != m.env.ablation) {
      throw std::invalid_argument("--ablation " + name + ": " + m.policy + " was not trained with that switch alone" +
                                  " (its file: local " + (own.local ? "on" : "off") + ", no_labels " +
                                  (own.no_labels ? "on" : "off") + ", no_foot_labels " +
                                  (own.no_foot_labels ? "on" : "off") + ")");
    }
    methods.push_back(m);
  }
  fs::create_directories(a.out);
  std::printf("suite %s: %zu sequence(s); preparing scenes in %s/scenes\n", a.suite.c_str(), suite.sequences.size(),
              a.out.c_str());
  const auto clips =
      rl::prepare_suite(suite, a.out, [](const std::string& line) { std::printf("  %s\n", line.c_str()); });
  for (const auto& c : clips) {
    std::printf("  %-8s %-28s %5.2f s  %s\n", rl::category_name(c.category), c.clip.name.c_str(),
                c.clip.motion.duration_s(), c.clip.origin.c_str());
  }
  std::vector<rl::MethodResult> results;
  auto progress = [](const rl::SequenceResult& r) {
    std::printf("  %-8s %-28s %s  %.2f of %.2f s (%s), E_root %.3f m, E_ori %.3f rad, E_joint %.3f rad",
                rl::category_name(r.category), r.name.c_str(), r.success ? "success" : "failure", r.play.survived_s,
                r.play.duration_s, r.play.ended_by.c_str(), r.play.root_error_m, r.play.root_orientation_error_rad,
                r.play.joint_error_rad);
    if (r.trials > 0) std::printf("; perturbed %d of %d", r.trial_successes, r.trials);
    std::printf("\n");
    std::fflush(stdout);
  };
  for (const Method& m : methods) {
    const scenebot::control::Policy policy = scenebot::control::Policy::load(m.policy);
    std::printf("%s%s: %s\n", m.name.c_str(), a.via_dds ? " (deployment services over DDS)" : "", m.policy.c_str());
    if (a.via_dds) {
      scenebot::cli::DdsEvalOptions o;
      o.dds = a.dds;
      o.domain = a.domain;
      o.work_dir = (fs::path(a.out) / "dds").string();
      results.push_back(scenebot::cli::evaluate_via_dds(m.name, m.policy, clips, m.env, o, progress));
    } else {
      results.push_back(rl::evaluate(m.name, policy, clips, m.env, progress, a.trials));
    }
  }
  if (a.mpc) {  // the sampling MPC: no training, the scene part of its model (sim::TrackingMpc)
    const auto& o = a.mpc_options;
    const std::string method = o.prior ? std::string("MPC over a policy (simulation only)") : kMpcMethod;
    std::printf(
        "%s: %d rollouts x %.2f s, %d knots, noise %.2f, feedback %.2f, balance %.2f, height weight %.2f, %d "
        "thread(s)\n",
        method.c_str(), o.rollouts, o.horizon_s, o.knots, o.noise, o.feedback, o.balance, o.height_weight, o.threads);
    results.push_back(rl::evaluate(
        method,
        [&](const rl::Clip& clip, const rl::Perturbation&) {  // evaluated without trials: never perturbed
          return scenebot::cli::play_mpc_with_progress(clip, o, suite.env);
        },
        clips, progress));
  }
  std::printf("\n%s\n", rl::table_markdown(results).c_str());
  rl::ReportInputs report;
  report.title = "SceneBot sim-to-sim evaluation" + std::string(a.via_dds ? " (via DDS)" : "");
  report.subtitle = (a.policy.empty() ? std::string("the MPC") : "policy " + a.policy) + ", suite " + a.suite + ", " +
                    std::to_string(clips.size()) + " sequence(s)";
  if (a.videos) {
    const scenebot::control::Policy policy = scenebot::control::Policy::load(methods.front().policy);
    for (const rl::EvalClip& clip : clips) {
      const std::string mp4 = (fs::path(a.out) / "videos" / (clip.clip.name + ".mp4")).string();
      try {
        const auto v = scenebot::cli::render_rollout(clip, policy, methods.front().env, {mp4, 640, 480, true, ""});
        std::printf("  video %s (%d frames)\n", mp4.c_str(), v.frames);
        report.videos[clip.clip.name] = mp4;
      } catch (const std::runtime_error& e) {
        std::printf("  video of %s skipped: %s\n", clip.clip.name.c_str(), e.what());
      }
      std::fflush(stdout);
    }
  }
  rl::write_evaluation(results, a.out, report);
  std::printf("wrote %s/table.md, table.csv, radar.png, report.html\n", a.out.c_str());
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_eval_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Sim-to-sim evaluation of a policy (and its ablations) or of the MPC over a suite: the paper's table");
  cmd->add_option("--policy", a->policy, "policy file (.safetensors, from scenebot train)")->check(CLI::ExistingFile);
  cmd->add_option("--suite", a->suite, "evaluation suite (YAML; trainer/configs/eval_suite.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", a->out, "output folder: table.md, table.csv, radar.png, report.html, plots/, scenes/")
      ->capture_default_str();
  cmd->add_flag(
      "--videos", a->videos,
      "also render the policy's rollout on every sequence (the reference as a ghost) into videos/ and the report");
  cmd->add_option("--method", a->method, "the policy's row name")->capture_default_str();
  cmd->add_option(
      "--ablation", a->ablations,
      "NAME=POLICY, a policy trained with an ablation switch (NAME: no-label, no-foot-label, local); repeatable");
  cmd->add_flag("!--no-zeroed-row", a->zeroed_row, "leave out the row with the contact labels zeroed at test time");
  cmd->add_flag("--via-dds", a->via_dds,
                "run each sequence through the deployment services over loopback DDS (scenebot-sim, -robot, -odometry, "
                "-fusion, -reference, -policy under scenebot-launch) instead of in-process");
  cmd->add_option("--dds", a->dds, "DDS vendor for --via-dds")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}))
      ->capture_default_str();
  cmd->add_option("--trials", a->trials.count,
                  "robustness: also play every sequence N times from perturbed starts (the training's start noise, "
                  "scaled by --trial-noise, trial k seeded k); the table adds their success rate")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  cmd->add_option("--trial-noise", a->trials.start_noise, "share of the training's start-noise ranges for --trials")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_flag("--mpc", a->mpc,
                "also a row for the sampling MPC (no policy, no training: can the sequences be tracked at all?); "
                "10-20x slower than real time on 2 cores");
  add_mpc_options(cmd, a->mpc_options, "--mpc-");
  cmd->add_option("--domain", a->domain, "DDS domain for --via-dds")->check(CLI::Range(0, 232))->capture_default_str();
  cmd->callback([a, &exit_code] { exit_code = run_eval(*a); });
}

}  // namespace scenebot::cli
