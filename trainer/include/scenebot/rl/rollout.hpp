#pragma once
// Rollouts without libtorch: a motion library (clips with their scenes and label tracks, adaptive
// start sampling per clip) and a rollout engine that steps a vector of tracking environments with
// the exported policy (Eigen) plus Gaussian exploration noise. The learner runs one in-process;
// `scenebot-worker` runs one per process and ships the batches over DDS.

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "scenebot/control/policy.hpp"
#include "scenebot/core/thread_pool.hpp"
#include "scenebot/motion/label_track.hpp"
#include "scenebot/motion/motion.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/scene/reference_check.hpp"
#include "scenebot/sim/start_sampler.hpp"
#include "scenebot/sim/tracking_env.hpp"

namespace scenebot::rl {

using control::RunningNormalizer;
using motion::LabelTrack;

struct Clip {
  std::string name;
  std::string scene;           ///< a scene.xml path
  motion::RobotMotion motion;  ///< at 50 Hz
  LabelTrack labels;           ///< one row per frame (all zeros for free-space clips)
  double weight = 1;
  std::string origin;           ///< where it came from (the motion file, "reconstructed from ...", "generated ...")
  scene::ReferenceCheck check;  ///< can a body follow it (scenebot check): balance and labels, per frame
  std::string teacher;          ///< its expert's policy file, for distillation (ClipConfig::teacher)
};

/// Loads every clip of the config (retargeting human motions, resampling to 50 Hz, cutting
/// [start_s, end_s)); throws naming the file and field. Clips with `reconstruct` or `generate`
/// get their scene built first, into `scene_dir`/NAME/ (scenebot reconstruct's folder). Each
/// clip's reference is checked (Clip::check); an infeasible one is named in a warning.
std::vector<Clip> load_clips(const TrainConfig& config, const std::string& scene_dir = "");
/// The same for any list of the config's clips (`field` names it in errors: "validation").
std::vector<Clip> load_clips(const TrainConfig& config, const std::vector<ClipConfig>& clips, const std::string& field,
                             const std::string& scene_dir = "");

/// A G1 sitting clip at 50 Hz a body can follow (scenebot check: 0 frames outside the support):
/// 1 s standing, 1.5 s down with the centre of mass over the soles (trunk leaned, arms forward,
/// shins inclined) until the pelvis is over a seat `seat_height_m` high, 0.5 s sitting back (the
/// feet slide 10 cm forward, the trunk straightens), 1 s seated, the same back, 1.5 s up, 1 s
/// standing. Throws std::invalid_argument for a seat out of 0.3..0.45 m, or one the G1 cannot sit
/// on this way (naming the phase and the joint at its limit).
motion::RobotMotion generate_sit_motion(double seat_height_m);

/// Chooses clips (by weight and recent failure rate) and start frames (StartSampler per clip).
class MotionLibrary final {
 public:
  MotionLibrary(std::vector<Clip> clips, std::uint64_t seed);
  int size() const { return static_cast<int>(clips_.size()); }
  const Clip& clip(int i) const { return clips_[static_cast<std::size_t>(i)]; }
  const std::vector<Clip>& clips() const { return clips_; }
  /// A (clip, start frame) pair.
  std::pair<int, int> sample();
  void report(int clip, int start, int end, bool failed);
  /// Folds the reports into the sampling probabilities (once per iteration).
  void update();
  std::string state() const;
  /// Restores state(); clips appended to the config since start fresh. Returns how many clips it
  /// restored; throws where the saved clips are not the first ones of this library.
  int set_state(const std::string& state);

 private:
  std::vector<Clip> clips_;
  std::vector<sim::StartSampler> samplers_;
  std::vector<double> fail_ema_;
  std::vector<double> episodes_, failures_;
  std::mt19937_64 rng_;
};

/// What one rollout produced, laid out step-major: index (step * num_envs + env).
struct Batch {
  int num_envs = 0, num_steps = 0, obs_dim = 0, priv_dim = 0, act_dim = 0;
  std::uint32_t policy_version = 0;
  std::vector<float> obs, priv, actions, log_probs, rewards;
  std::vector<std::uint8_t> dones;         ///< 0 running, 1 terminated (fall, contact mismatch), 2 clip end
  std::vector<float> last_obs, last_priv;  ///< the states after the last step (bootstrap)
  /// With teachers (RolloutEngine::set_teachers): each sample's expert action (the teacher's mean
  /// for the clip the environment plays), act_dim per sample; empty otherwise.
  std::vector<float> teacher_actions;
  // statistics over the episodes that ended in this batch
  std::array<double, sim::kNumRewardTerms> term_sums{};  ///< per step, summed over all steps
  int episodes = 0, clip_ends = 0;
  double episode_length_sum = 0;  ///< in steps
  std::size_t samples() const { return static_cast<std::size_t>(num_envs) * static_cast<std::size_t>(num_steps); }
};

class RolloutEngine final {
 public:
  /// `envs` environments over the library's clips on `threads` threads; all randomness from `seed`.
  RolloutEngine(const TrainConfig& config, MotionLibrary& library, int envs, int threads, std::uint64_t seed);
  ~RolloutEngine();
  RolloutEngine(const RolloutEngine&) = delete;
  RolloutEngine& operator=(const RolloutEngine&) = delete;

  int obs_dim() const;
  static constexpr int priv_dim() { return static_cast<int>(sim::TrackingEnv::kPrivilegedDim); }
  int num_envs() const;

  /// Steps every environment `steps` times with `policy` (mean + exp(log_std) noise).
  Batch collect(const control::Policy& policy, std::uint32_t policy_version, int steps);
  /// The root assist's scale for the next collect() (the trainer anneals it per iteration).
  void set_root_assist(double scale) { root_assist_ = scale; }
  /// One expert per library clip (by index; kept by pointer) whose action collect() records for
  /// every sample of that clip (Batch::teacher_actions); empty: none recorded. An expert trained
  /// without the run's ablation reads the unablated observation (an ablated student distilled
  /// from the same experts as the full one). Throws std::invalid_argument naming the clip when the
  /// count or an expert's inputs do not fit.
  void set_teachers(std::vector<const control::Policy*> teachers);
  /// Starts a fresh episode in every environment (checkpoint boundaries).
  void restart_all();
  /// The random generators, for checkpoints (the library's state is separate). Checkpoints are
  /// taken at episode boundaries: set_state() restores the generators, then restarts every
  /// environment exactly as restart_all() would have in the run that saved them.
  std::string state() const;
  void set_state(const std::string& state);

 private:
  struct Slot;
  void start(int env);
  sim::TrackingEnv& env_for(Slot& slot, int clip);
  const TrainConfig& config_;
  MotionLibrary& library_;
  std::uint64_t seed_;
  std::vector<std::unique_ptr<Slot>> slots_;
  /// Per clip, built with its first environment: the reference its environments share.
  std::vector<std::shared_ptr<const sim::TrackingReference>> references_;
  double root_assist_ = 0;
  std::vector<const control::Policy*> teachers_;
  std::vector<bool> teacher_unablated_;  ///< by clip: its teacher reads TrackingEnv::unablated_observation()
  core::ThreadPool pool_;
};

}  // namespace scenebot::rl
