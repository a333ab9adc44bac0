#pragma once
// A trained policy on its clips, deterministically (the action mean, no exploration noise), from
// the clip's first frame to its end or the first termination: how long it survives and how well it
// tracks. `scenebot play POLICY CONFIG` prints this; the demo runs it on the committed policy.

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/control/policy.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/tracking_mpc.hpp"

namespace scenebot::rl {

struct PlayResult {
  std::string clip;
  double duration_s = 0;       ///< the clip's length
  double survived_s = 0;       ///< until the end or the termination
  std::string ended_by;        ///< sim::termination_name(): "clip end", "fall (right ankle height)" (the rule), ...
  bool fell = false;           ///< ended by anything but the clip's end
  double mean_reward = 0;      ///< per step (Table 2 terms, unscaled)
  double body_error_m = 0;     ///< mean over steps of the mean tracked-body position error, root frame
  double joint_error_rad = 0;  ///< mean absolute joint-angle error over steps and joints
  /// The same per joint (robot::g1::kJoints order), mean over steps.
  std::array<double, robot::g1::kNumJoints> joint_error_per_joint_rad{};
  double root_error_m = 0;  ///< mean global root position error
  double max_root_error_m = 0;
  double root_orientation_error_rad = 0;  ///< mean angle between the root orientations
  double max_root_height_error_m = 0;     ///< terrain success: under 0.2 m
  /// Labelled contacts (label = 1) that the simulation also shows, over all labelled (link, frame)
  /// pairs; NaN for a clip without labels.
  double contact_accuracy = 0;
  // objects (a scene with an "object" body and its trajectory)
  bool has_object = false;
  bool object_released = false;  ///< the magic force let go: the hands took the object
  /// From the magic force's release to the end of the grasp (or of the run), the object stayed
  /// within 0.2 m of its reference trajectory. False when the force never let go.
  bool object_held = false;
  double object_max_error_m = 0;  ///< over the frames after the release, up to the grasp's end
  /// How long the run went with its object in hand or still to be taken: survived_s when the
  /// object was held; otherwise until the grasp that never came (the labels' first frame with
  /// both wrists on it) or the step the object fell 0.2 m off its trajectory. The trainer judges a
  /// clip with an object by this, not by survival (a robot standing still survives a carry).
  double object_kept_s = 0;
  // sitting (a pelvis-on-terrain label)
  bool wants_seat = false;
  bool seat_touched = false;  ///< the pelvis touched the terrain while its label asked for it
  std::vector<double> time_s, pelvis_height_m, reference_height_m, body_error_per_step_m, root_error_per_step_m,
      joint_error_per_step_rad, reward_per_step;
};

/// Mean joint error of the joint groups a reader asks about first: legs (hips, knees, ankles),
/// waist, arms (shoulders, elbows) and wrists, in that order.
std::array<double, 4> joint_group_errors(const PlayResult& r);

/// Called after every policy step with the environment's new state (for videos).
using StepObserver = std::function<void(const sim::TrackingEnv& env)>;

/// Where each of the five key links (control::contact's label order: wrists, feet, pelvis) was at
/// every policy step and where its reference was (world frame), with each label and the contact
/// the simulation measured: `scenebot play --trace` and `scenebot mpc --trace` write it as CSV, to
/// find out why a clip falls (a swing foot caught on a box's edge is a terrain contact well under
/// its reference; a foot that only lags is in the air behind it).
class LinkTrace {
 public:
  struct Row {
    double time_s = 0;  ///< since the run's start
    int frame = 0;      ///< the reference frame the step was scored against
    std::array<std::array<double, 3>, control::contact::kNumLinks> robot_w{}, reference_w{};
    control::contact::Labels labels{}, contacts{};
    std::array<float, control::kNumLabels> contact_force_n{};
  };
  /// An observer for play() / play_mpc() that appends a row per step to this trace.
  StepObserver observer();
  const std::vector<Row>& rows() const { return rows_; }
  /// Header and one line per row; throws std::runtime_error naming the path when it cannot be written.
  void write_csv(const std::string& path) const;

 private:
  void record(const sim::TrackingEnv& env);
  std::vector<Row> rows_;
  int start_frame_ = -1;  ///< set by the first row
  std::array<int, control::contact::kNumLinks> robot_body_{};
  std::array<std::size_t, control::contact::kNumLinks> reference_body_{};
};

/// A perturbed start, for robustness trials (`scenebot eval --trials`): the training's start noise
/// (sim::StartNoise, BeyondMimic's ranges: root moved and turned, velocities kicked, joints offset)
/// with every range scaled by `start_noise`, drawn from `seed`. 0: the clip's own first frame.
struct Perturbation {
  double start_noise = 0;
  std::uint64_t seed = 1;
};

/// Throws std::invalid_argument when the policy's layout does not fit the environment config.
PlayResult play(const Clip& clip, const control::Policy& policy, const EnvConfig& env, int start_frame = 0,
                const StepObserver& observer = {}, const Perturbation& perturbation = {});

/// Anything that turns the environment's state into the next action (29 floats).
using Controller = std::function<void(const sim::TrackingEnv& env, std::span<float> action)>;
/// The same run and scores with any controller whose actions follow `rule`.
PlayResult play(const Clip& clip, const Controller& controller, control::ActionRule rule, const EnvConfig& env,
                int start_frame = 0, const StepObserver& observer = {}, const Perturbation& perturbation = {});
/// The environment options play() runs under: `env`'s, deterministic (no start noise but the
/// perturbation's, no pushes, no drift termination), with the controller's action rule.
sim::EnvOptions play_options(const EnvConfig& env, control::ActionRule rule, const Perturbation& perturbation = {});

/// The clip under the sampling MPC (sim::TrackingMpc; reference-offset actions, no training),
/// scored as play() scores a policy. `progress` (if set) is called after each step with the
/// steps done and the steps the clip has.
PlayResult play_mpc(const Clip& clip, const sim::MpcOptions& mpc, const EnvConfig& env, int start_frame = 0,
                    const StepObserver& observer = {}, const std::function<void(int, int)>& progress = {},
                    sim::MpcStats* stats = nullptr);

/// Steps of an expert, for a behaviour-cloning warm start (TrainConfig::demonstrations): per step
/// the policy's observation and the critic's privileged inputs before it, the expert's action, the
/// action executed (the expert's plus noise) and the reward; `dones` as Batch's (the last step 1
/// on a fall, 2 at the clip's end).
struct Demonstration {
  std::string clip;
  int obs_dim = 0, priv_dim = 0, layout_version = 0;
  std::vector<float> obs, priv, expert, executed, rewards;
  std::vector<std::uint8_t> dones;
  std::size_t steps() const { return rewards.size(); }
};

/// The clip under the MPC from its first frame with Gaussian noise of std `noise` (action units,
/// from `seed`) added to every executed action (DART's noise injection: the expert's clean plans
/// label states off its own path, so a student learns to come back), recorded into `out`; scored
/// as play_mpc() scores it.
/// With `lead` (a policy by the reference-offset rule), the policy plays the clip up to
/// `lead_until_s` and the MPC takes over from the state it reached, recording from there: the
/// expert's actions on the states the policy itself visits (DAgger's labels, where cloning the
/// expert's own path leaves the student lost).
PlayResult record_mpc_demonstration(const Clip& clip, const sim::MpcOptions& mpc, const EnvConfig& env, double noise,
                                    std::uint64_t seed, Demonstration& out,
                                    const std::function<void(int, int)>& progress = {},
                                    const control::Policy* lead = nullptr, double lead_until_s = 0);
/// One npz (numpy opens it): obs [steps, obs_dim], priv, expert and executed [steps, 29] (float32),
/// reward, done [steps], run [steps] (the demonstration's index), clips (names), layout_version.
/// Throws std::runtime_error naming the path.
void write_demonstrations(const std::vector<Demonstration>& demos, const std::string& path);
/// What write_demonstrations() wrote; throws std::runtime_error naming the path and the array
/// when it is not such a file.
std::vector<Demonstration> read_demonstrations(const std::string& path);

}  // namespace scenebot::rl
