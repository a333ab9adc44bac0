#pragma once
// Tracking without training: predictive sampling (MJPC's simplest planner, Howell et al. 2022) over
// the same environment the policy trains in. Every 50 Hz step it tries `rollouts` action plans
// from the plant's exact state, each on a copy of the environment (same scene, reference, labels
// and rewards), and executes the first action of the plan with the highest return over the
// horizon. A plan is a piecewise-linear spline of `knots` actions over the horizon, in the policy's
// action space (with the reference-offset rule a zero plan is PD tracking of the reference); the
// candidates are the last best plan shifted to now, the zero plan, and the last best plus Gaussian
// noise on its knots. With a temperature the new plan is instead MPPI's (Williams et al. 2017):
// the candidates averaged with weights exp((return - best return) / temperature). Every rollout,
// and the action executed, adds joint and centre-of-mass feedback to the plan (MpcOptions::feedback,
// ::balance): on the training gains no open-loop plan keeps the G1 up. No DDS: the same controller
// interface (an action per step) as the policy.
//
// Deterministic for a seed whatever the thread count: the noise is drawn in candidate order
// before the rollouts, and each rollout starts from a full copy of the plant's state.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "scenebot/control/policy.hpp"
#include "scenebot/core/thread_pool.hpp"
#include "scenebot/sim/tracking_env.hpp"

namespace scenebot::sim {

struct MpcOptions {
  int rollouts = 32;           ///< candidate plans per replan (>= 2: the nominal and the zero plan)
  double horizon_s = 0.5;      ///< lookahead (MJPC's humanoid tasks: 0.35-0.5 s)
  int knots = 4;               ///< spline knots over the horizon (>= 2)
  double noise = 0.2;          ///< std of the knots' perturbations, in action units
  double fall_penalty = 50.0;  ///< subtracted from a rollout's return when it ends in a fall
  double temperature = 0;      ///< 0: the best candidate (predictive sampling); > 0: MPPI's weighted mean
  /// Joint feedback inside every rollout and in the executed action: the plan's action plus the
  /// offset that makes each joint as stiff around the reference as Unitree's hold gains would
  /// (target += (hold_kp / kp - 1) (q_ref - q)); 0 = off, 1 = the hold stiffness, between: a share.
  double feedback = 0.5;
  /// Balance feedback inside every rollout and in the executed action, StandController's rule
  /// about the reference instead of the soles' middle: both ankles' targets move by
  /// balance x (15 rad/m x CoM error + 2 rad/(m/s) x pelvis velocity error), the errors against the
  /// reference's centre of mass in the robot's heading frame (pitch from forward, roll from sideways).
  /// The G1 is an inverted pendulum on its ankles (their PD is 1/3 of m g h): without it every
  /// candidate falls within a second on a standing reference. 0 = off.
  double balance = 1.0;
  /// A policy under the plans (MPC as an improvement over a learned controller, not training-free):
  /// every rollout step, and the action executed, adds the policy's action at that state to the
  /// plan's, so the zero plan is the policy alone and the plans are residuals over it. It must take
  /// the environments' observations (their layout) and act by the reference-offset rule. Empty:
  /// the plans alone (tracking without training).
  std::shared_ptr<const control::Policy> prior;
  /// The box carried as the suite scores it (rl::success): up to the last frame whose labels put
  /// both wrists on the object, a rollout ends like a fall once the object, let go by the assist,
  /// is 0.2 m or more off its trajectory, and loses object_weight x error / 0.2 m a step before
  /// that; from the first such frame it loses object_weight a step while the assist still holds
  /// the object (the hands have not taken it). The training reward has no such term: without it
  /// the MPC plays a carry to its end with the box on the floor. 0 = off; clips without an object
  /// are unaffected.
  double object_weight = 1.0;
  /// The suite's terrain rule (rl::success: the root's height within 0.2 m of the reference's) in
  /// every rollout's return: a rollout ends like a fall once the root is 0.2 m or more off the
  /// reference's height, and loses height_weight x error / 0.2 m a step before that. The training
  /// reward's root term hardly sees 0.2 m (its kernel is 0.3 m wide, and it is one term of many),
  /// so without it the MPC climbs a box with its pelvis sagging past the rule. 0 = off.
  double height_weight = 0.0;
  int threads = 2;
  std::uint64_t seed = 1;
};

/// What the last replan saw (for logs and the benchmark).
struct MpcStats {
  long replans = 0;
  long rollout_steps = 0;           ///< environment steps simulated by all replans
  double best_return = 0;           ///< of the last replan
  double nominal_return = 0;        ///< the shifted previous plan's, last replan
  int best_candidate = 0;           ///< 0 nominal, 1 zero plan, 2.. noisy
  long best_counts[3] = {0, 0, 0};  ///< how often the nominal, the zero plan, a noisy plan won
};

class TrackingMpc final {
 public:
  /// `make` builds one rollout environment: the same scene, reference, labels and options as the
  /// plant the planner will be asked about (one per thread is built here). Throws
  /// std::invalid_argument on options out of range.
  TrackingMpc(const std::function<std::unique_ptr<TrackingEnv>()>& make, MpcOptions options);

  /// Plans from `plant`'s current state and writes the action to apply now (29 floats).
  void plan(const TrackingEnv& plant, std::span<float> action);
  /// Forgets the plan (a new episode).
  void reset();
  const MpcStats& stats() const { return stats_; }
  const MpcOptions& options() const { return options_; }
  int horizon_steps() const { return horizon_steps_; }

 private:
  using Plan = std::vector<float>;  ///< knots x 29, knot-major
  /// The plan's action at `t_s` after its first knot (linear between knots, the last one held).
  void action_at(const Plan& plan, double t_s, float* out) const;
  /// The plan re-timed so that its first knot is `shift_s` later (the previous plan shifted to now).
  Plan shifted(const Plan& plan, double shift_s) const;
  double rollout(TrackingEnv& env, const TrackingEnv& plant, const Plan& plan, long& steps) const;
  /// The object term of one rollout step (options_.object_weight); nullopt: the object is lost.
  std::optional<double> object_cost(const TrackingEnv& env) const;
  /// The root-height term of one rollout step (options_.height_weight); nullopt: 0.2 m or more off.
  std::optional<double> height_cost(const TrackingEnv& env) const;
  /// Adds the prior's action, the joint feedback (options_.feedback) and the balance feedback at
  /// `env`'s state to the 29 actions in `action`.
  void add_feedback(const TrackingEnv& env, float* action) const;
  /// The reference's centre of mass and its velocity per frame (for `balance`), once per reference.
  void cache_reference_com(const TrackingEnv& plant);

  MpcOptions options_;
  int horizon_steps_ = 0;
  double knot_spacing_s_ = 0;
  std::vector<std::unique_ptr<TrackingEnv>> workers_;  ///< one per thread
  core::ThreadPool pool_;
  std::mt19937_64 rng_;
  const TrackingReference* com_of_ = nullptr;  ///< the reference ref_com_ belongs to
  std::vector<Eigen::Vector3d> ref_com_, ref_com_vel_;
  Plan nominal_;
  bool has_nominal_ = false;
  std::vector<Plan> candidates_;
  std::vector<double> returns_;
  std::vector<long> steps_;
  MpcStats stats_;
};

}  // namespace scenebot::sim
