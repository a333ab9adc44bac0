#include "scenebot/sim/tracking_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "scenebot/control/observation.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace scenebot::sim {

namespace {
constexpr int kJoints = static_cast<int>(robot::g1::kNumJoints);
constexpr double kStep_s = 1.0 / control::kPolicyHz;
constexpr int kPelvisBody = 1;  // the robot's root body (SimRobot checks it: the free joint on "pelvis" first)
}  // namespace

TrackingMpc::TrackingMpc(const std::function<std::unique_ptr<TrackingEnv>()>& make, MpcOptions options)
    : options_(options), pool_(std::max(1, options.threads)), rng_(options.seed) {
  if (options_.rollouts < 2)
    throw std::invalid_argument("mpc: rollouts " + std::to_string(options_.rollouts) + " (at least 2)");
  if (options_.knots < 2) throw std::invalid_argument("mpc: knots " + std::to_string(options_.knots) + " (at least 2)");
  if (options_.threads < 1)
    throw std::invalid_argument("mpc: threads " + std::to_string(options_.threads) + " (at least 1)");
  if (!(options_.horizon_s >= kStep_s) || !std::isfinite(options_.horizon_s)) {
    throw std::invalid_argument("mpc: horizon " + std::to_string(options_.horizon_s) + " s (at least one 0.02 s step)");
  }
  if (!(options_.noise >= 0) || !std::isfinite(options_.noise)) throw std::invalid_argument("mpc: noise must be >= 0");
  if (!std::isfinite(options_.fall_penalty)) throw std::invalid_argument("mpc: fall_penalty must be finite");
  if (!(options_.temperature >= 0) || !std::isfinite(options_.temperature))
    throw std::invalid_argument("mpc: temperature must be >= 0");
  if (!(options_.feedback >= 0) || !std::isfinite(options_.feedback))
    throw std::invalid_argument("mpc: feedback must be >= 0");
  if (!(options_.balance >= 0) || !std::isfinite(options_.balance))
    throw std::invalid_argument("mpc: balance must be >= 0");
  if (!(options_.object_weight >= 0) || !std::isfinite(options_.object_weight))
    throw std::invalid_argument("mpc: object_weight must be >= 0");
  if (!(options_.height_weight >= 0) || !std::isfinite(options_.height_weight))
    throw std::invalid_argument("mpc: height_weight must be >= 0");
  horizon_steps_ = static_cast<int>(std::lround(options_.horizon_s / kStep_s));
  knot_spacing_s_ = horizon_steps_ * kStep_s / (options_.knots - 1);
  for (int t = 0; t < options_.threads; ++t) workers_.push_back(make());
  if (options_.prior) {
    const std::size_t obs = workers_.front()->observation().size();
    if (static_cast<std::size_t>(options_.prior->obs_dim()) != obs || options_.prior->act_dim() != kJoints ||
        options_.prior->action_rule() != control::ActionRule::kReferenceOffset) {
      throw std::invalid_argument("mpc: the prior policy takes " + std::to_string(options_.prior->obs_dim()) +
                                  " observations and gives " + std::to_string(options_.prior->act_dim()) +
                                  " actions; the environment gives " + std::to_string(obs) +
                                  " and takes 29 by the reference-offset rule");
    }
  }
  const std::size_t plan_size = static_cast<std::size_t>(options_.knots) * kJoints;
  nominal_.assign(plan_size, 0.0f);
  candidates_.assign(static_cast<std::size_t>(options_.rollouts), Plan(plan_size, 0.0f));
  returns_.assign(candidates_.size(), 0.0);
  steps_.assign(candidates_.size(), 0);
}

void TrackingMpc::reset() {
  std::fill(nominal_.begin(), nominal_.end(), 0.0f);
  has_nominal_ = false;
}

void TrackingMpc::action_at(const Plan& plan, double t_s, float* out) const {
  const double u = std::clamp(t_s / knot_spacing_s_, 0.0, static_cast<double>(options_.knots - 1));
  const int k = std::min(static_cast<int>(u), options_.knots - 2);
  const auto w = static_cast<float>(u - k);
  const float* a = plan.data() + static_cast<std::ptrdiff_t>(k) * kJoints;
  const float* b = a + kJoints;
  for (int j = 0; j < kJoints; ++j) out[j] = (1.0f - w) * a[j] + w * b[j];
}

TrackingMpc::Plan TrackingMpc::shifted(const Plan& plan, double shift_s) const {
  Plan out(plan.size());
  for (int k = 0; k < options_.knots; ++k)
    action_at(plan, k * knot_spacing_s_ + shift_s, out.data() + static_cast<std::ptrdiff_t>(k) * kJoints);
  return out;
}

void TrackingMpc::cache_reference_com(const TrackingEnv& plant) {
  const TrackingReference* ref = plant.reference().get();
  if (options_.balance <= 0 || ref == com_of_) return;
  const mjModel* m = plant.robot().model();
  DataPtr d = make_data(m);
  const motion::RobotMotion& motion = ref->motion;
  ref_com_.resize(static_cast<std::size_t>(motion.num_frames()));
  for (int f = 0; f < motion.num_frames(); ++f) {
    set_qpos(m, d.get(), motion, f);
    mj_kinematics(m, d.get());
    mj_comPos(m, d.get());
    ref_com_[static_cast<std::size_t>(f)] = Eigen::Vector3d(d->subtree_com + 3 * kPelvisBody);
  }
  ref_com_vel_.assign(ref_com_.size(), Eigen::Vector3d::Zero());
  for (std::size_t f = 1; f + 1 < ref_com_.size(); ++f)
    ref_com_vel_[f] = (ref_com_[f + 1] - ref_com_[f - 1]) * (0.5 * motion.fps);
  com_of_ = ref;
}

void TrackingMpc::add_feedback(const TrackingEnv& env, float* action) const {
  const mjData* d = env.robot().data();
  const mjtNum* qpos = d->qpos + 7;  // the pelvis free joint, then the 29 hinges
  const auto f = static_cast<std::size_t>(env.frame());
  if (options_.prior) {
    float prior[kJoints];
    options_.prior->act(env.observation(), std::span<float>(prior, kJoints));
    for (int j = 0; j < kJoints; ++j) action[j] += prior[j];
  }
  if (options_.feedback > 0) {
    const auto& q_ref = env.reference()->motion.joint_pos[f];
    for (int j = 0; j < kJoints; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const double gain = options_.feedback * (robot::g1::kJoints[jj].hold_kp / robot::g1::training_kp(jj) - 1.0);
      action[j] += static_cast<float>(gain * (q_ref[j] - qpos[j]) / robot::g1::action_scale(jj));
    }
  }
  if (options_.balance > 0) {
    constexpr int kLeftAnklePitch = 4, kLeftAnkleRoll = 5, kRightAnklePitch = 10, kRightAnkleRoll = 11;
    const Eigen::Vector3d e = Eigen::Vector3d(d->subtree_com + 3 * kPelvisBody) - ref_com_[f];
    const Eigen::Vector3d v = Eigen::Vector3d(d->qvel[0], d->qvel[1], d->qvel[2]) - ref_com_vel_[f];
    const double qw = d->qpos[3], qx = d->qpos[4], qy = d->qpos[5], qz = d->qpos[6];      // the heading: the
    const double yaw = std::atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));  // body x in the plane
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double ex = c * e.x() + s * e.y(), ey = -s * e.x() + c * e.y();
    const double vx = c * v.x() + s * v.y(), vy = -s * v.x() + c * v.y();
    const double pitch = options_.balance * (15.0 * ex + 2.0 * vx);
    const double roll = -options_.balance * (15.0 * ey + 2.0 * vy);
    for (int j : {kLeftAnklePitch, kRightAnklePitch})
      action[j] += static_cast<float>(pitch / robot::g1::action_scale(static_cast<std::size_t>(j)));
    for (int j : {kLeftAnkleRoll, kRightAnkleRoll})
      action[j] += static_cast<float>(roll / robot::g1::action_scale(static_cast<std::size_t>(j)));
  }
}

std::optional<double> TrackingMpc::object_cost(const TrackingEnv& env) const {
  constexpr double kLost_m = 0.2;  // rl::success's rule for a held object
  const ObjectAssist* assist = env.object_assist();
  const TrackingReference& ref = *env.reference();
  const int f = env.frame();
  if (options_.object_weight <= 0 || assist == nullptr || ref.grasp_first < 0 || f > ref.grasp_last) return 0.0;
  if (!assist->released()) return f >= ref.grasp_first ? options_.object_weight : 0.0;
  const double error = assist->position_error(env.robot().data(), f / ref.motion.fps);
  if (error >= kLost_m) return std::nullopt;
  return options_.object_weight * error / kLost_m;
}

std::optional<double> TrackingMpc::height_cost(const TrackingEnv& env) const {
  constexpr double kOff_m = 0.2;  // rl::success's terrain rule
  if (options_.height_weight <= 0) return 0.0;
  const double z = env.robot().data()->qpos[2];
  const double error = std::abs(z - env.reference()->motion.root_pos_w[static_cast<std::size_t>(env.frame())].z());
  if (error >= kOff_m) return std::nullopt;
  return options_.height_weight * error / kOff_m;
}

double TrackingMpc::rollout(TrackingEnv& env, const TrackingEnv& plant, const Plan& plan, long& steps) const {
  env.copy_state_from(plant);
  float action[kJoints];
  double ret = 0;
  steps = 0;
  for (int s = 0; s < horizon_steps_; ++s) {
    action_at(plan, s * kStep_s, action);
    add_feedback(env, action);
    const StepResult r = env.step(std::span<const float>(action, kJoints));
    ++steps;
    const std::optional<double> object = object_cost(env);
    const std::optional<double> height = height_cost(env);
    if (!object || !height) {
      ret -= options_.fall_penalty;
      break;
    }
    ret += r.reward - *object - *height;
    if (r.termination == Termination::kTimeOut) break;  // the clip's end: nothing left to track
    if (r.termination != Termination::kNone) {
      ret -= options_.fall_penalty;
      break;
    }
  }
  return ret;
}

void TrackingMpc::plan(const TrackingEnv& plant, std::span<float> action) {
  if (action.size() != static_cast<std::size_t>(kJoints))
    throw std::invalid_argument("mpc: the action buffer needs 29 floats");
  cache_reference_com(plant);
  // candidates: 0 the last best plan shifted to now, 1 the zero plan (PD on the reference), then noise
  candidates_[0] = has_nominal_ ? shifted(nominal_, kStep_s) : nominal_;
  std::fill(candidates_[1].begin(), candidates_[1].end(), 0.0f);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(options_.noise));
  for (std::size_t c = 2; c < candidates_.size(); ++c) {
    for (std::size_t i = 0; i < candidates_[c].size(); ++i) candidates_[c][i] = candidates_[0][i] + noise(rng_);
  }
  const int threads = pool_.threads();
  pool_.parallel_for(options_.rollouts, [&](int c) {
    TrackingEnv& env = *workers_[static_cast<std::size_t>(c % threads)];  // index c runs on worker c % threads
    returns_[static_cast<std::size_t>(c)] =
        rollout(env, plant, candidates_[static_cast<std::size_t>(c)], steps_[static_cast<std::size_t>(c)]);
  });
  std::size_t best = 0;
  for (std::size_t c = 1; c < returns_.size(); ++c) {
    if (returns_[c] > returns_[best]) best = c;
  }
  if (options_.temperature > 0) {  // MPPI: every candidate, weighted by its return
    std::fill(nominal_.begin(), nominal_.end(), 0.0f);
    double total = 0;
    for (std::size_t c = 0; c < candidates_.size(); ++c) {
      const double w = std::exp((returns_[c] - returns_[best]) / options_.temperature);
      total += w;
      for (std::size_t i = 0; i < nominal_.size(); ++i) nominal_[i] += static_cast<float>(w) * candidates_[c][i];
    }
    for (float& v : nominal_) v = static_cast<float>(v / total);
  } else {
    nominal_ = candidates_[best];
  }
  has_nominal_ = true;
  action_at(nominal_, 0.0, action.data());
  add_feedback(plant, action.data());
  ++stats_.replans;
  for (const long s : steps_) stats_.rollout_steps += s;
  stats_.best_return = returns_[best];
  stats_.nominal_return = returns_[0];
  stats_.best_candidate = static_cast<int>(best);
  ++stats_.best_counts[std::min<std::size_t>(best, 2)];
}

}  // namespace scenebot::sim
