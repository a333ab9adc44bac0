#pragma once
// The training environment: our G1 in a scene (a reconstruction folder or any G1 scene), tracking a
// reference motion and its contact-label track through the controller interface of DESIGN.md:
// observations from scenebot::control's table, PD at every 0.005 s physics step (4 per action),
// the reward terms of the paper's Table 2 (each logged), and its terminations.
//
// A reconstructed scene with an object (a body "object" and object_trajectory.csv beside
// scene.xml) gets the magic force (ObjectAssist) at every physics step until the hands hold it.
// Domain randomization is drawn from EnvOptions::randomization; adaptive start sampling is
// StartSampler's; VectorEnv steps many of these on threads.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "scenebot/control/action.hpp"
#include "scenebot/control/observation.hpp"
#include "scenebot/motion/motion.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/sim/object_assist.hpp"
#include "scenebot/sim/sim_robot.hpp"

namespace scenebot::sim {

/// Reward terms in the paper's Table 2 order; values are weighted (their sum is the reward).
enum RewardTerm : int {
  kRootOrientation,
  kRootPosition,
  kBodyPosition,
  kBodyOrientation,
  kBodyLinVel,
  kBodyAngVel,
  kJointPosition,  ///< ours, not Table 2: the body terms cannot see an arm's twist (below)
  kContactCorrect,
  kContactDuration,
  kActionRate,
  kJointLimit,
  kUndesiredContacts,
  kNumRewardTerms
};
std::string_view reward_term_name(int term);

struct RewardSpec {
  double weight;
  double sigma;  ///< for the tracking terms: exp(-err^2 / sigma^2)
};
/// Table 2: tracking terms exp(-err^2/sigma^2) with their weights; contact terms; penalties.
/// kJointPosition (exp of minus the mean squared joint error over 1 rad^2) is not in the paper: the
/// body-orientation kernel (sigma 0.4 rad) saturates once an arm is 1-2 rad off and then gives no
/// gradient back (a walking policy drifted into holding both shoulder yaws and wrist rolls there,
/// body orientation 0.08 of 1); the joint term's wide kernel still pays for every step back.
inline constexpr std::array<RewardSpec, kNumRewardTerms> kRewardSpecs{{{0.5, 0.4},
                                                                       {0.5, 0.3},
                                                                       {1.0, 0.3},
                                                                       {1.0, 0.4},
                                                                       {1.0, 1.0},
                                                                       {1.0, 3.14},
                                                                       {0.5, 1.0},
                                                                       {0.5, 0.0},
                                                                       {0.5, 0.0},
                                                                       {-0.1, 0.0},
                                                                       {-10.0, 0.0},
                                                                       {-0.1, 0.0}}};

enum class Termination { kNone, kFall, kContactMismatch, kDrift, kTimeOut };
std::string_view termination_name(Termination t);

/// Domain randomization, drawn per environment at construction (physics) and per episode (delay)
/// from `seed` (which also seeds the start noise and the pushes). Ranges are [min, max].
struct DomainRandomization {
  bool enabled = false;
  std::uint64_t seed = 1;
  std::array<double, 2> friction_scale{0.6, 1.2};  ///< every geom's sliding friction
  std::array<double, 2> mass_scale{0.9, 1.1};      ///< every robot body's mass
  double torso_com_offset_m = 0.025;               ///< each axis, uniform in +-
  int max_action_delay_steps = 1;                  ///< policy steps an action waits, 0..max
};

/// Reference-state starts with noise, BeyondMimic's ranges (its MotionCommand pose_range,
/// velocity_range, joint_position_range): each episode's first state is the reference frame with
/// the root moved and turned, its velocities kicked and every joint offset, uniform in +-range
/// (joints then clamped to their soft range). Without it the policy learns a thin tube around
/// one trajectory.
struct StartNoise {
  bool enabled = false;
  std::array<double, 3> position_m{0.05, 0.05, 0.01};
  std::array<double, 3> rotation_rad{0.1, 0.1, 0.2};  ///< roll, pitch, yaw (world axes)
  std::array<double, 3> lin_vel_m_s{0.5, 0.5, 0.2};   ///< world frame
  std::array<double, 3> ang_vel_rad_s{0.52, 0.52, 0.78};
  double joint_rad = 0.1;
};

/// Pushes (BeyondMimic's push_robot): every 1-3 s the root's linear and angular velocity (world
/// frame) change by a kick uniform in +-range.
struct Pushes {
  bool enabled = false;
  std::array<double, 2> interval_s{1.0, 3.0};
  std::array<double, 3> lin_vel_m_s{0.5, 0.5, 0.2};
  std::array<double, 3> ang_vel_rad_s{0.52, 0.52, 0.78};
};

/// The root assist (DESIGN.md "Training on CPU"): a spring-damper wrench on the pelvis toward the
/// reference root pose, the robot-side twin of the object's magic force. At scale 1 it holds the
/// robot up (a 35 kg robot sags 0.35 m); training anneals the scale to 0 so the policy learns to
/// walk where the assist keeps it, then to balance on its own.
struct RootAssistGains {
  double kp_n_per_m = 1000.0;
  double kd_n_s_per_m = 150.0;
  double kp_nm_per_rad = 200.0;
  double kd_nm_s_per_rad = 20.0;
};

struct EnvOptions {
  DomainRandomization randomization{};
  StartNoise start_noise{};
  Pushes pushes{};
  /// How an action becomes PD targets (control::ActionRule; stored in the policy file).
  control::ActionRule action_rule = control::ActionRule::kDefaultOffset;
  double root_assist = 0;  ///< scale of RootAssistGains, 0 = off (set_root_assist changes it)
  RootAssistGains root_assist_gains{};
  control::Ablation ablation{};
  /// The observation table built (control::Layout): a policy's own (Policy::layout()) when one plays.
  int layout_version = control::Layout::kVersion;
  double fall_height_error_m = 0.25;  ///< BeyondMimic's root / key-link height error
  double fall_tilt = 0.8;             ///< |projected gravity - reference's|
  /// Horizontal root position error that ends the episode (kDrift); 0 = never. Without it a
  /// policy that keeps its balance but lags the reference loses only the small root term.
  double max_root_drift_m = 0;
  /// A labelled contact missing for longer than its link's window ends the episode (kContactMismatch),
  /// counted once the label has been on for that window (the time to reach it); 0 = never. Feet are
  /// off by default: their tracking terms and the height termination cover them.
  double foot_contact_window_s = 0;
  double hand_contact_window_s = 1.0;
  double pelvis_contact_window_s = 1.0;
  double contact_window_s(control::contact::Link link) const {
    return control::contact::is_foot(link)   ? foot_contact_window_s
           : control::contact::is_hand(link) ? hand_contact_window_s
                                             : pelvis_contact_window_s;
  }
  double soft_limit_factor = 0.95;   ///< joint-limit penalty outside this share of the range
  double undesired_contact_n = 1.0;  ///< forces above this on links other than ankles and wrists
                                     ///< (and the pelvis while its own label is on)
};

struct StepResult {
  double reward = 0;
  std::array<double, kNumRewardTerms> terms{};
  Termination termination = Termination::kNone;
  /// With kFall, the rule that ended it: "root height", "tilt", "left ankle height", "right
  /// ankle height", "left wrist height" or "right wrist height" (the first that held).
  std::string_view fall_rule;
};

/// What every environment on one clip reads and none changes: the reference at 50 Hz, its label
/// track, its bodies by forward kinematics and the policy's reference frame of every frame. A
/// 30 s clip's is about 6 MB: training shares one per clip across its environments (1,920 of
/// them for 64 slots x 30 clips) rather than one each.
struct TrackingReference {
  motion::RobotMotion motion;
  std::vector<std::array<std::uint8_t, control::kNumLabels>> labels;  ///< one row per frame
  motion::BodyTrajectories bodies;
  std::vector<msg::ReferenceFrame> frames;
  /// The grasp: the first and last frame whose labels put both wrists on the object (-1: none).
  int grasp_first = -1, grasp_last = -1;
  /// `labels` has one row per frame (empty: free-space tracking, all zeros); the motion must be at
  /// the policy rate (50 Hz); `model` is the G1 (any scene's). Throws std::invalid_argument
  /// naming the problem.
  static std::shared_ptr<const TrackingReference> make(
      const mjModel* model, motion::RobotMotion motion,
      std::vector<std::array<std::uint8_t, control::kNumLabels>> labels);
};

class TrackingEnv final {
 public:
  /// `labels` has one row per reference frame (empty: free-space tracking, all zeros). The
  /// reference must be at the policy rate (50 Hz). Throws std::invalid_argument naming the problem.
  TrackingEnv(const std::string& scene, motion::RobotMotion reference,
              std::vector<std::array<std::uint8_t, control::kNumLabels>> labels, EnvOptions options = {});
  /// The same on a reference shared with other environments (TrackingReference::make).
  TrackingEnv(const std::string& scene, std::shared_ptr<const TrackingReference> reference, EnvOptions options = {});

  /// Reference-state initialisation: the robot takes reference frame `frame` (pose and velocity),
  /// with the start noise when it is on.
  void reset(int frame);
  /// One policy step: PD targets from the action by the options' rule (control::action_to_targets),
  /// 4 physics steps, then observation, reward and termination for the new state.
  StepResult step(std::span<const float> action);
  /// Puts the robot exactly on reference frame `frame` (no physics) and scores it: for tests and
  /// for checking a reference against its scene.
  StepResult score_reference(int frame);
  /// Puts the robot at frame `pose_frame` of another motion, at rest (no physics), and scores it
  /// against reference frame `frame`: how the rewards judge a pose that is off the reference.
  StepResult score_pose(int frame, const motion::RobotMotion& pose, int pose_frame);

  std::span<const float> observation() const { return observation_; }
  /// The observation without the options' ablation (every label, the root state even when
  /// `local`): what a DAgger teacher trained without the ablation reads while an ablated student
  /// plays. observation() itself when no ablation is on.
  std::span<const float> unablated_observation() const { return unablated_.empty() ? observation_ : unablated_; }
  /// The critic's extra inputs (asymmetric actor-critic), kPrivilegedDim floats: root linear
  /// velocity in the root frame (3), root height error (1), tracked-body position errors against
  /// the anchor-aligned reference, in the robot's heading frame (13 x 3), ground-truth contacts in label order (10),
  /// floor friction (1); the object, zeros without one (issue #18 item 4): its position from the
  /// wrists' midpoint and from the magic force's target, its velocity, all in the heading frame
  /// (3 x 3), and whether the force has let go (1).
  std::span<const float> privileged() const { return privileged_; }
  static constexpr std::size_t kPrivilegedDim = 64;
  /// The randomization generator's state, for checkpoints that resume exactly.
  std::string rng_state() const;
  void set_rng_state(const std::string& state);
  const control::Layout& layout() const { return layout_; }
  int frame() const { return frame_; }
  int num_frames() const { return ref_->motion.num_frames(); }
  const std::shared_ptr<const TrackingReference>& reference() const { return ref_; }
  const SimRobot& robot() const { return robot_; }
  /// The floor's sliding friction after randomization (for checks and logs).
  double floor_friction() const;
  int pushes() const { return pushes_; }
  /// The magic force, when the scene has an object.
  const ObjectAssist* object_assist() const { return assist_ ? &*assist_ : nullptr; }
  int action_delay() const { return action_delay_; }
  /// Scales the root assist from the next step on (training anneals it; 0 = off).
  void set_root_assist(double scale);
  /// Takes `other`'s episode state (simulation, frame, last actions, contact timers, random
  /// generator, object assist) so that the next step() gives what other.step() would. `other` is
  /// an environment built from the same scene, reference and options (a planner's rollout copy of
  /// its plant); throws std::invalid_argument when scene or reference length differ.
  void copy_state_from(const TrackingEnv& other);

 private:
  void init();  ///< the constructors' rest, once robot_ and ref_ are there
  void set_state_from_reference(int frame);
  void add_start_noise();
  Eigen::Vector3d uniform_kick(const std::array<double, 3>& range);  ///< each axis uniform in +-range
  void apply_root_assist(int target_frame);
  /// Where the object's trajectory is carried (ObjectAssist::set_follow): the reference onto the
  /// robot's root (x, y, heading) while both hands hold it, else nowhere (identity).
  Eigen::Isometry3d object_follow() const;
  StepResult evaluate(std::span<const float> action);

  SimRobot robot_;
  std::shared_ptr<const TrackingReference> ref_;
  EnvOptions options_;
  control::Layout layout_;
  control::Layout unablated_layout_;    ///< unablated_observation()'s
  std::vector<int> tracked_bodies_;     ///< model body ids of the bodies scored
  std::vector<int> tracked_ref_index_;  ///< their index in ref_->bodies
  int frame_ = 0;
  std::vector<float> observation_, privileged_, action_, previous_action_;
  std::vector<float> unablated_;  ///< empty without an ablation
  std::array<double, control::kNumLabels> contact_time_s_{};
  std::array<double, control::kNumLabels> missing_time_s_{};
  std::array<double, control::kNumLabels> label_time_s_{};  ///< how long each label has been on
  // domain randomization
  std::mt19937_64 rng_;
  double next_push_s_ = 0;
  int action_delay_ = 0;
  int pushes_ = 0;
  std::optional<ObjectAssist> assist_;
  int pelvis_ = 0;                     ///< the robot's root body
  std::vector<char> contact_allowed_;  ///< per body: may touch anything (ankles, wrists)
  std::vector<std::vector<float>> pending_actions_;
};

}  // namespace scenebot::sim
