#include "scenebot/rl/play.hpp"

#include <cmath>
#include <stdexcept>

namespace scenebot::rl {

PlayResult play(const Clip& clip, const control::Policy& policy, const EnvConfig& env, int start_frame) {
  sim::EnvOptions o;
  o.ablation = env.ablation;
  o.fall_height_error_m = env.fall_height_error_m;
  o.fall_tilt = env.fall_tilt;
  sim::TrackingEnv e(clip.scene, clip.motion, clip.labels, o);
  if (policy.obs_dim() != static_cast<int>(e.layout().dim())) {
    throw std::invalid_argument("policy takes " + std::to_string(policy.obs_dim()) + " observations, the environment gives " +
                                std::to_string(e.layout().dim()) + " (an ablation mismatch?)");
  }
  e.reset(start_frame);
  PlayResult r;
  r.clip = clip.name;
  r.duration_s = (clip.motion.num_frames() - 1 - start_frame) / control::kPolicyHz;
  r.ended_by = "clip end";
  std::vector<float> action(robot::g1::kNumJoints);
  int steps = 0;
  while (true) {
    policy.act(e.observation(), action);
    const sim::StepResult s = e.step(action);
    ++steps;
    const mjData* d = e.robot().data();
    const mjModel* m = e.robot().model();
    const auto f = static_cast<std::size_t>(e.frame());
    // body errors: the privileged block after root velocity (3) and height error (1), 13 x 3
    const auto priv = e.privileged();
    double body = 0;
    for (std::size_t b = 0; b < 13; ++b) body += std::hypot(priv[4 + 3 * b], priv[5 + 3 * b], priv[6 + 3 * b]);
    body /= 13;
    double joint = 0;
    for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
      joint += std::abs(d->qpos[m->jnt_qposadr[j + 1]] - clip.motion.joint_pos[f][static_cast<Eigen::Index>(j)]);
    }
    joint /= robot::g1::kNumJoints;
    const double root = (Eigen::Vector3d(d->qpos[0], d->qpos[1], d->qpos[2]) - clip.motion.root_pos_w[f]).norm();
    r.mean_reward += s.reward;
    r.body_error_m += body;
    r.joint_error_rad += joint;
    r.root_error_m += root;
    r.max_root_error_m = std::max(r.max_root_error_m, root);
    r.time_s.push_back(steps / control::kPolicyHz);
    r.pelvis_height_m.push_back(d->qpos[2]);
    r.reference_height_m.push_back(clip.motion.root_pos_w[f].z());
    r.body_error_per_step_m.push_back(body);
    if (s.termination != sim::Termination::kNone) {
      if (s.termination == sim::Termination::kFall) r.ended_by = "fall";
      if (s.termination == sim::Termination::kContactMismatch) r.ended_by = "contact mismatch";
      break;
    }
  }
  r.survived_s = steps / control::kPolicyHz;
  r.mean_reward /= steps;
  r.body_error_m /= steps;
  r.joint_error_rad /= steps;
  r.root_error_m /= steps;
  return r;
}

}  // namespace scenebot::rl
