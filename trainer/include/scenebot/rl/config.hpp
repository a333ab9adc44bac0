#pragma once
// The training configuration (`scenebot train CONFIG`), read from YAML and validated at load:
// every error names the file, line and field. Paths are relative to the config file; a path that
// starts with "data:" is inside the shared data folder ($SCENEBOT_DATA).
//
//   seed: 1
//   iterations: 1000
//   output: runs/walk            # checkpoint.pt, policy.safetensors, metrics.csv, curves.png
//   checkpoint_every: 25         # iterations; every env restarts at these boundaries
//   init_from: ../policies/walk/checkpoint.pt   # optional: start from another run's networks
//   init_actor_from: ../policies/walk/policy_best.safetensors   # optional, with init_from: its actor
//   distill_iterations: 0        # > 0: DAgger from each clip's `teacher` first, then PPO
//   demonstrations: demos.npz    # optional: behaviour cloning from `scenebot mpc --demos` first
//                                # (or a list of files: [anchor.npz, teacher.npz], one batch)
//   demonstration_epochs: 50
//   demonstration_weight: 0.05   # optional: keep them in every update (DAPG's cloning term)
//   envs: 32                     # in-process environments (also each worker's count)
//   threads: 2                   # rollout threads in the learner's process
//   steps_per_env: 24
//   workers: 0                   # 0: roll out in-process; N >= 1: wait for N scenebot-worker processes
//   transport: {domain_id: 0}    # for workers (common/core/config.hpp's transport fields)
//   ppo: {hidden: [512, 256, 128], learning_rate: 1.0e-3, desired_kl: 0.01, clip: 0.2,
//         entropy: 0.005, gamma: 0.99, lambda: 0.95, epochs: 5, minibatches: 4,
//         value_coef: 1.0, max_grad_norm: 1.0, init_noise_std: 1.0, reward_scale: 0.02,
//         torch_threads: 2}
//   env: {randomization: false, start_noise: true, pushes: true, action_rule: default_offset,
//         local: false, no_labels: false, no_foot_labels: false,
//         layout_version: 3,     # the observation table (2: no arm references); a resume carries over
//         fall_height_error_m: 0.25, fall_tilt: 0.8, max_root_drift_m: 0,   # 0: no drift end
//         foot_contact_window_s: 0, hand_contact_window_s: 1.0, pelvis_contact_window_s: 1.0}  # 0: off
//   motions:
//     - {motion: data:g1_lafan1_csv/walk1_subject1.csv, fps: 30, start_s: 0, end_s: 12,
//        scene: flat, labels: "", weight: 1, mirror: false,   # mirror: its left/right mirror too
//        teacher: ../policies/walk_many/policy_best.safetensors}   # its expert, for distillation
//     - {dir: scenes/climb}      # a `scenebot reconstruct` folder: scene.xml, motion.csv, labels.csv
//     - {motion: data:holosoma/..., reconstruct: true}   # its scene rebuilt into OUTPUT/scenes/NAME
//     - {name: sit_0.40, generate: sit, seat_height_m: 0.40}   # a generated sitting clip and seat
//   validation:                  # optional, the same fields: held-out clips that judge the run
//     - {motion: data:g1_lafan1_csv/walk3_subject1.csv, fps: 30, start_s: 60, end_s: 75}

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "scenebot/control/observation.hpp"
#include "scenebot/sim/tracking_env.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::rl {

struct PpoConfig {
  std::vector<int> hidden{512, 256, 128};
  double learning_rate = 1e-3;
  double desired_kl = 0.01;  ///< the learning rate adapts to keep the KL near this (0: fixed rate)
  double clip = 0.2;
  double entropy = 0.005;
  double gamma = 0.99;
  double lambda = 0.95;
  int epochs = 5;
  int minibatches = 4;
  double value_coef = 1.0;
  double max_grad_norm = 1.0;
  double init_noise_std = 1.0;
  double reward_scale = 0.02;  ///< rewards are per second (x the 0.02 s policy step), as IsaacLab's
  int torch_threads = 2;
};

/// The root assist's annealing: `scale` up to `from_iteration`, then linearly to 0 at
/// `until_iteration` (absolute iterations, so a resumed run continues the schedule).
struct RootAssistSchedule {
  double scale = 0;
  int from_iteration = 0;
  int until_iteration = 0;
  double at(int iteration) const;
};

struct EnvConfig {
  bool randomization = false;
  bool start_noise = true;  ///< reference-state starts with BeyondMimic's noise (sim::StartNoise)
  bool pushes = true;       ///< velocity kicks every 1-3 s (sim::Pushes)
  control::ActionRule action_rule = control::ActionRule::kDefaultOffset;
  RootAssistSchedule root_assist{};
  control::Ablation ablation{};
  /// The observation table (`env.layout_version`, default this build's newest): a run pinned to an
  /// older one trains on it; play() sets a policy's own
  int layout_version = control::Layout::kVersion;
  double fall_height_error_m = 0.25;
  double fall_tilt = 0.8;
  double max_root_drift_m = 0;
  /// sim::EnvOptions' contact windows per link kind (0: a missed contact never ends an episode)
  double foot_contact_window_s = 0;
  double hand_contact_window_s = 1.0;
  double pelvis_contact_window_s = 1.0;
  /// The environment options these give (randomization seeded by the caller). Evaluation
  /// (rl::play) turns the start noise, the pushes and the contact windows off.
  sim::EnvOptions options() const;
};

struct ClipConfig {
  std::string name;    ///< for logs and the policy's metadata
  std::string motion;  ///< a robot motion file (G1 CSV, npz) or a human one (retargeted at load)
  std::string scene;   ///< a scene.xml; "flat" or empty = our G1 on a plane
  std::string labels;  ///< a labels.csv (scenebot reconstruct's); empty = free space (all zeros)
  double fps = 0;      ///< for CSV motions (0: the format's default)
  double start_s = 0;
  double end_s = 0;  ///< 0: to the end
  double weight = 1;
  bool reconstruct = false;  ///< build scene and labels from the motion first (hindsight reconstruction)
  std::string generate;      ///< "sit": a generated sitting clip (no motion file), its seat reconstructed
  double seat_height_m = 0.45;
  /// Also the clip mirrored left/right (motion::mirror; name NAME_mirror): a flat clip on the same
  /// floor, a reconstructed or generated one with its scene rebuilt from the mirrored motion (not a
  /// clip with a given scene: that scene is not mirrored). In a suite: two sequences.
  bool mirror = false;
  /// The clip moved rigidly in the world (an invariance check: `scenebot play --move/--turn`, or
  /// `move: [x, y]` and `turn_deg:`): turned about z through the origin, then shifted in x and y;
  /// a clip that builds its scene builds it around the moved motion. Not for a given scene.
  std::array<double, 2> move_m{0, 0};
  double turn_deg = 0;
  bool moved() const { return move_m[0] != 0 || move_m[1] != 0 || turn_deg != 0; }
  /// The expert policy (.safetensors) that labels this clip's states while a student is distilled
  /// from it (TrainConfig::distill_iterations); its observation layout must be the student's.
  std::string teacher;
};

struct TrainConfig {
  std::string source;  ///< the config file
  std::uint64_t seed = 1;
  int iterations = 100;
  std::string output = "runs/train";
  int checkpoint_every = 25;
  /// Every this many iterations (a multiple of checkpoint_every; 0 = never) the policy plays each
  /// clip deterministically from its first frame (rl::play): the validation clips where there are
  /// any, else the training clips; the best so far is kept as OUTPUT/policy_best.safetensors (most
  /// of the clips survived, then the lowest root error).
  int eval_every = 0;
  /// A checkpoint.pt of another run to start from (its networks, normalizers, learning rate and
  /// Adam state, not its iteration) when OUTPUT has no checkpoint yet: fine-tuning, and ablations that
  /// share a starting point. Empty: random initial weights.
  std::string init_from;
  /// With init_from: a policy file (a policy_best or any snapshot of the run) whose actor, action
  /// noise and observation normalizer replace the checkpoint's; the critic, the optimizer and the
  /// privileged normalizer stay the checkpoint's. A run keeps one checkpoint, its last, while the
  /// snapshot a sweep of the suite picks is often earlier: this starts from that one. It must have
  /// the run's hidden layers and observation table (refused by name otherwise).
  std::string init_actor_from;
  /// DAgger (one policy from per-category experts): for this many iterations the student plays
  /// and the actor learns its clips' teachers' actions on the states it visits (mean squared
  /// error; the critic learns the returns as PPO's does); PPO after. 0: PPO throughout.
  int distill_iterations = 0;
  /// An expert's demonstrations (`scenebot mpc --demos`, rl::write_demonstrations) that a run
  /// clones before its first iteration (not when it resumes; after `init_from`'s networks when
  /// given): the normalizers take their statistics, then the actor learns their expert actions and
  /// the critic their returns (the distillation update), demonstration_epochs times. Several
  /// files are one batch, their runs one after another.
  std::vector<std::string> demonstrations;
  int demonstration_epochs = 50;
  /// Above 0, the demonstrations also stay in every PPO update (DAPG): the actor's loss adds this
  /// weight times the squared action error to them (rl::Ppo::keep_demonstrations), on a fresh
  /// start and on resuming alike. 0: the warm start only.
  double demonstration_weight = 0;
  int envs = 16;
  int threads = 2;
  int steps_per_env = 24;
  int workers = 0;
  double worker_timeout_s = 30;               ///< an iteration re-requests rollouts after this long without enough
  transport::TransportConfig transport{};     ///< by the one rule (config::choose_transport): environment over the file
  std::string transport_summary = "default";  ///< where vendor and domain came from, for the start line
  PpoConfig ppo{};
  EnvConfig env{};
  std::vector<ClipConfig> motions;
  /// Held-out clips (field `validation`): judged instead of the training clips, which measure
  /// memory rather than generalisation. May be empty.
  std::vector<ClipConfig> validation;
};

/// Throws config::ConfigError naming the file, line and field.
TrainConfig load_train_config(const std::string& path);

/// The command-line names of the paper's ablations, as `scenebot train --ablation` and
/// `scenebot-worker --ablation` take them: "local", "no-label", "no-foot-label".
inline const std::vector<std::string> kAblationNames{"local", "no-label", "no-foot-label"};
/// Turns on the switch `name` names (one of kAblationNames; throws std::invalid_argument otherwise).
void switch_on(control::Ablation& ablation, const std::string& name);

}  // namespace scenebot::rl
