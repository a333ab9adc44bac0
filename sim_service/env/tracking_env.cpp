#include "scenebot/sim/tracking_env.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "scenebot/robot/crc.hpp"
#include "scenebot/sim/motion_kinematics.hpp"

namespace scenebot::sim {
namespace {

namespace g1 = robot::g1;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// Bodies whose pose and velocity relative to the root are scored (BeyondMimic-like set).
constexpr const char* kTrackedBodies[] = {"torso_link",
                                          "left_hip_roll_link",
                                          "right_hip_roll_link",
                                          "left_knee_link",
                                          "right_knee_link",
                                          "left_ankle_roll_link",
                                          "right_ankle_roll_link",
                                          "left_shoulder_roll_link",
                                          "right_shoulder_roll_link",
                                          "left_elbow_link",
                                          "right_elbow_link",
                                          "left_wrist_yaw_link",
                                          "right_wrist_yaw_link"};
constexpr std::size_t kLeftHand = 11, kRightHand = 12;  // the wrists' places in kTrackedBodies
// Links allowed to touch things (ankles and wrists), by name.
constexpr const char* kContactLinks[] = {"left_ankle_roll_link", "right_ankle_roll_link", "left_wrist_yaw_link",
                                         "right_wrist_yaw_link"};

double angle_between(const Quaterniond& a, const Quaterniond& b) { return a.angularDistance(b); }

// The middle of joint j's range and the half-width of its soft share (`factor` of the range).
std::pair<double, double> soft_range(std::size_t j, double factor) {
  const auto& spec = g1::kJoints[j];
  return {0.5 * (spec.lower_rad + spec.upper_rad), 0.5 * (spec.upper_rad - spec.lower_rad) * factor};
}

}  // namespace

std::string_view reward_term_name(int term) {
  static constexpr std::string_view kNames[kNumRewardTerms] = {
      "root_orientation", "root_position", "body_position",  "body_orientation",
      "body_lin_vel",     "body_ang_vel",  "joint_position", "contact_correct",
      "contact_duration", "action_rate",   "joint_limit",    "undesired_contacts"};
  return term >= 0 && term < kNumRewardTerms ? kNames[term] : "?";
}

std::string_view termination_name(Termination t) {
  switch (t) {
    case Termination::kNone:
      return "none";
    case Termination::kFall:
      return "fall";
    case Termination::kContactMismatch:
      return "contact mismatch";
    case Termination::kDrift:
      return "root drift";
    case Termination::kTimeOut:
      return "clip end";
  }
  return "?";
}

std::shared_ptr<const TrackingReference> TrackingReference::make(
    const mjModel* model, motion::RobotMotion motion,
    std::vector<std::array<std::uint8_t, control::kNumLabels>> labels) {
  auto r = std::make_shared<TrackingReference>();
  r->motion = std::move(motion);
  r->labels = std::move(labels);
  r->motion.validate("tracking reference");
  if (std::abs(r->motion.fps - control::kPolicyHz) > 1e-6) {
    throw std::invalid_argument("tracking reference: " + std::to_string(r->motion.fps) +
                                " Hz, the policy runs at 50 Hz (resample it)");
  }
  if (r->motion.num_frames() < 2) throw std::invalid_argument("tracking reference: fewer than 2 frames");
  if (r->labels.empty()) r->labels.assign(static_cast<std::size_t>(r->motion.num_frames()), {});
  if (r->labels.size() != static_cast<std::size_t>(r->motion.num_frames())) {
    throw std::invalid_argument("tracking reference: " + std::to_string(r->labels.size()) + " label rows for " +
                                std::to_string(r->motion.num_frames()) + " frames");
  }
  r->bodies = forward_kinematics(model, r->motion);
  r->frames = reference_frames(r->motion, r->bodies, r->labels);
  using namespace control::contact;
  for (int f = 0; f < static_cast<int>(r->labels.size()); ++f) {
    const auto& l = r->labels[static_cast<std::size_t>(f)];
    if (l[label_index(kLeftWrist, kObject)] && l[label_index(kRightWrist, kObject)]) {
      r->grasp_last = f;
      if (r->grasp_first < 0) r->grasp_first = f;
    }
  }
  return r;
}

TrackingEnv::TrackingEnv(const std::string& scene, motion::RobotMotion reference,
                         std::vector<std::array<std::uint8_t, control::kNumLabels>> labels, EnvOptions options)
    : robot_(scene),
      options_(options),
      layout_(options.ablation, options.layout_version),
      unablated_layout_(control::Ablation{}, options.layout_version) {
  ref_ = TrackingReference::make(robot_.model(), std::move(reference), std::move(labels));
  init();
}

TrackingEnv::TrackingEnv(const std::string& scene, std::shared_ptr<const TrackingReference> reference,
                         EnvOptions options)
    : robot_(scene),
      ref_(std::move(reference)),
      options_(options),
      layout_(options.ablation, options.layout_version),
      unablated_layout_(control::Ablation{}, options.layout_version) {
  if (!ref_) throw std::invalid_argument("tracking reference: none given");
  init();
}

void TrackingEnv::init() {
  const mjModel* m = robot_.model();
  for (const char* name : kTrackedBodies) {
    const int b = mj_name2id(m, mjOBJ_BODY, name);
    if (b < 0) throw std::invalid_argument(robot_.scene_path() + ": no body '" + name + "'");
    tracked_bodies_.push_back(b);
    const auto it = std::find(ref_->bodies.body_names.begin(), ref_->bodies.body_names.end(), name);
    tracked_ref_index_.push_back(static_cast<int>(it - ref_->bodies.body_names.begin()));
  }
  observation_.assign(layout_.dim(), 0.0f);
  if (options_.ablation != control::Ablation{}) unablated_.assign(unablated_layout_.dim(), 0.0f);
  privileged_.assign(kPrivilegedDim, 0.0f);
  action_.assign(g1::kNumJoints, 0.0f);
  previous_action_.assign(g1::kNumJoints, 0.0f);
  pelvis_ = m->body_rootid[tracked_bodies_[0]];
  contact_allowed_.assign(static_cast<std::size_t>(m->nbody), 0);
  for (const char* name : kContactLinks) {
    const int b = mj_name2id(m, mjOBJ_BODY, name);
    if (b < 0) throw std::invalid_argument(robot_.scene_path() + ": no body '" + name + "'");
    contact_allowed_[static_cast<std::size_t>(b)] = 1;
  }
  set_root_assist(options_.root_assist);
  const int object = mj_name2id(m, mjOBJ_BODY, "object");
  const std::filesystem::path trajectory =
      std::filesystem::path(robot_.scene_path()).parent_path() / "object_trajectory.csv";
  if (object > 0 && std::filesystem::exists(trajectory)) {
    assist_.emplace(m, object, ObjectTrajectory::read_csv(trajectory.string()));
  }
  const DomainRandomization& dr = options_.randomization;
  rng_.seed(dr.seed);
  if (dr.enabled) {
    mjModel* mm = robot_.mutable_model();
    std::uniform_real_distribution<double> friction(dr.friction_scale[0], dr.friction_scale[1]);
    std::uniform_real_distribution<double> mass(dr.mass_scale[0], dr.mass_scale[1]);
    std::uniform_real_distribution<double> com(-dr.torso_com_offset_m, dr.torso_com_offset_m);
    const double f = friction(rng_);
    for (int g = 0; g < mm->ngeom; ++g) mm->geom_friction[3 * g] *= f;
    const int root = mm->body_rootid[tracked_bodies_[0]];
    for (int b = 1; b < mm->nbody; ++b) {
      if (mm->body_rootid[b] != root) continue;
      const double k = mass(rng_);
      mm->body_mass[b] *= k;
      for (int i = 0; i < 3; ++i) mm->body_inertia[3 * b + i] *= k;
    }
    for (int i = 0; i < 3; ++i) mm->body_ipos[3 * tracked_bodies_[0] + i] += com(rng_);  // torso
    mj_setConst(mm, robot_.mutable_data());
  }
  reset(0);
}

std::string TrackingEnv::rng_state() const {
  std::ostringstream out;
  out << rng_;
  return out.str();
}

void TrackingEnv::set_rng_state(const std::string& state) {
  std::istringstream in(state);
  in >> rng_;
  if (!in) throw std::invalid_argument("tracking env: a malformed random state");
}

void TrackingEnv::set_root_assist(double scale) {
  if (!std::isfinite(scale) || scale < 0)
    throw std::invalid_argument("root assist: scale " + std::to_string(scale) + " (must be >= 0)");
  options_.root_assist = scale;
  if (scale == 0) std::fill_n(robot_.mutable_data()->xfrc_applied + 6 * pelvis_, 6, 0.0);
}

void TrackingEnv::apply_root_assist(int target_frame) {
  const mjData* d = robot_.data();
  const auto f = static_cast<std::size_t>(target_frame);
  const RootAssistGains& g = options_.root_assist_gains;
  const double s = options_.root_assist;
  const Vector3d p(d->qpos[0], d->qpos[1], d->qpos[2]), v(d->qvel[0], d->qvel[1], d->qvel[2]);
  const Quaterniond q = Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
  const Vector3d w = q * Vector3d(d->qvel[3], d->qvel[4], d->qvel[5]);  // world frame
  const Eigen::AngleAxisd e(ref_->motion.root_quat_w[f] * q.conjugate());
  const double angle = e.angle() > M_PI ? e.angle() - 2 * M_PI : e.angle();
  const Vector3d force =
      s * (g.kp_n_per_m * (ref_->motion.root_pos_w[f] - p) + g.kd_n_s_per_m * (ref_->bodies.lin_vel_w[f][0] - v));
  const Vector3d torque =
      s * (g.kp_nm_per_rad * angle * e.axis() + g.kd_nm_s_per_rad * (ref_->bodies.ang_vel_w[f][0] - w));
  // at the pelvis's centre of mass (xfrc_applied's point), world frame
  mjtNum* out = robot_.mutable_data()->xfrc_applied + 6 * pelvis_;
  for (int k = 0; k < 3; ++k) {
    out[k] = force[k];
    out[3 + k] = torque[k];
  }
}

double TrackingEnv::floor_friction() const { return robot_.model()->geom_friction[0]; }

void TrackingEnv::set_state_from_reference(int frame) {
  const mjModel* m = robot_.model();
  mjData* d = robot_.mutable_data();
  const auto f = static_cast<std::size_t>(frame);
  set_qpos(m, d, ref_->motion, frame);
  // free joint velocity: linear in the world, angular in the pelvis frame
  const Vector3d v = ref_->bodies.lin_vel_w[f][0];
  const Vector3d w = ref_->motion.root_quat_w[f].conjugate() * ref_->bodies.ang_vel_w[f][0];
  for (int k = 0; k < 3; ++k) {
    d->qvel[k] = v[k];
    d->qvel[3 + k] = w[k];
  }
  for (std::size_t j = 0; j < g1::kNumJoints; ++j)
    d->qvel[m->jnt_dofadr[j + 1]] = ref_->bodies.joint_vel[f][static_cast<Eigen::Index>(j)];
  if (assist_) {  // the object starts on its reference too (the robot is on it: nothing to follow)
    assist_->set_follow(Eigen::Isometry3d::Identity());
    assist_->place(m, d, frame / ref_->motion.fps);
  }
  robot_.refresh();
}

Eigen::Isometry3d TrackingEnv::object_follow() const {
  // While both hands are labelled on the object: the reference moved onto the robot's root by the
  // body terms' rule (evaluate: turned by the heading between the roots, moved to the robot's root
  // in x and y), so a robot that tracks its bodies has its hands on the object even where it
  // walks a little off its reference; eased in over the grasp's first kFollowRamp_s. Otherwise
  // the file's trajectory (a box on the floor waits where it is).
  constexpr double kFollowRamp_s = 0.2;
  namespace contact = control::contact;
  const auto f = static_cast<std::size_t>(frame_);
  const std::size_t left = contact::label_index(contact::kLeftWrist, contact::kObject),
                    right = contact::label_index(contact::kRightWrist, contact::kObject);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (!ref_->labels[f][left] || !ref_->labels[f][right]) return t;
  const double w = std::clamp(std::min(label_time_s_[left], label_time_s_[right]) / kFollowRamp_s, 0.0, 1.0);
  const mjData* d = robot_.data();
  const Vector3d ref_p = ref_->motion.root_pos_w[f];
  const Quaterniond robot_q = Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
  const Quaterniond to_robot = control::heading(robot_q * ref_->motion.root_quat_w[f].conjugate());
  const Vector3d anchor(d->qpos[0], d->qpos[1], ref_p.z());
  t.linear() = Quaterniond::Identity().slerp(w, to_robot).toRotationMatrix();
  t.translation() = ref_p + w * (anchor - ref_p) - t.linear() * ref_p;  // ref_p onto the eased anchor
  return t;
}

Vector3d TrackingEnv::uniform_kick(const std::array<double, 3>& range) {
  Vector3d v;
  for (int k = 0; k < 3; ++k)
    v[k] = std::uniform_real_distribution<double>(-range[static_cast<std::size_t>(k)],
                                                  range[static_cast<std::size_t>(k)])(rng_);
  return v;
}

void TrackingEnv::add_start_noise() {
  const mjModel* m = robot_.model();
  mjData* d = robot_.mutable_data();
  const StartNoise& n = options_.start_noise;
  const Vector3d dp = uniform_kick(n.position_m), rpy = uniform_kick(n.rotation_rad);
  const Vector3d dv = uniform_kick(n.lin_vel_m_s), dw = uniform_kick(n.ang_vel_rad_s);
  const Quaterniond q0 = Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
  const Vector3d w_world = q0 * Vector3d(d->qvel[3], d->qvel[4], d->qvel[5]);
  const Quaterniond turn = Eigen::AngleAxisd(rpy.z(), Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(rpy.y(), Vector3d::UnitY()) *
                           Eigen::AngleAxisd(rpy.x(), Vector3d::UnitX());
  const Quaterniond q = (turn * q0).normalized();
  const Vector3d w_b = q.conjugate() * (w_world + dw);
  for (int k = 0; k < 3; ++k) {
    d->qpos[k] += dp[k];
    d->qvel[k] += dv[k];
    d->qvel[3 + k] = w_b[k];
  }
  d->qpos[3] = q.w();
  d->qpos[4] = q.x();
  d->qpos[5] = q.y();
  d->qpos[6] = q.z();
  std::uniform_real_distribution<double> joint(-n.joint_rad, n.joint_rad);
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    const auto [mid, half] = soft_range(j, options_.soft_limit_factor);
    mjtNum& qj = d->qpos[m->jnt_qposadr[j + 1]];
    qj = std::clamp(qj + joint(rng_), mid - half, mid + half);
  }
  robot_.refresh();
}

void TrackingEnv::copy_state_from(const TrackingEnv& other) {
  if (this == &other) return;
  if (other.robot_.scene_path() != robot_.scene_path() || other.num_frames() != num_frames()) {
    throw std::invalid_argument("TrackingEnv::copy_state_from: " + other.robot_.scene_path() + " with " +
                                std::to_string(other.num_frames()) +
                                " frames is not this environment's scene and reference (" + robot_.scene_path() + ", " +
                                std::to_string(num_frames()) + " frames)");
  }
  robot_.copy_state_from(other.robot_);
  frame_ = other.frame_;
  observation_ = other.observation_;
  unablated_ = other.unablated_;
  privileged_ = other.privileged_;
  action_ = other.action_;
  previous_action_ = other.previous_action_;
  contact_time_s_ = other.contact_time_s_;
  missing_time_s_ = other.missing_time_s_;
  label_time_s_ = other.label_time_s_;
  rng_ = other.rng_;
  next_push_s_ = other.next_push_s_;
  action_delay_ = other.action_delay_;
  pushes_ = other.pushes_;
  if (assist_ && other.assist_) *assist_ = *other.assist_;
  pending_actions_ = other.pending_actions_;
}

void TrackingEnv::reset(int frame) {
  frame_ = std::clamp(frame, 0, num_frames() - 1);
  set_state_from_reference(frame_);
  if (options_.start_noise.enabled) add_start_noise();
  std::fill(previous_action_.begin(), previous_action_.end(), 0.0f);
  std::fill(action_.begin(), action_.end(), 0.0f);
  contact_time_s_ = {};
  missing_time_s_ = {};
  label_time_s_ = {};
  const DomainRandomization& dr = options_.randomization;
  pending_actions_.clear();
  if (dr.enabled) action_delay_ = std::uniform_int_distribution<int>(0, dr.max_action_delay_steps)(rng_);
  if (options_.pushes.enabled) {
    std::uniform_real_distribution<double> interval(options_.pushes.interval_s[0], options_.pushes.interval_s[1]);
    next_push_s_ = robot_.time_s() + interval(rng_);
  }
  evaluate(action_);
}

StepResult TrackingEnv::step(std::span<const float> action) {
  if (action.size() != g1::kNumJoints)
    throw std::invalid_argument("step: the action has " + std::to_string(action.size()) + " values, not 29");
  previous_action_ = action_;
  // an action delay of k policy steps: the robot acts on the action of k steps ago
  pending_actions_.emplace_back(action.begin(), action.end());
  if (static_cast<int>(pending_actions_.size()) > action_delay_) {
    std::copy(pending_actions_.front().begin(), pending_actions_.front().end(), action_.begin());
    pending_actions_.erase(pending_actions_.begin());
  }
  const Pushes& push = options_.pushes;
  if (push.enabled && robot_.time_s() >= next_push_s_) {
    mjData* d = robot_.mutable_data();
    const Vector3d lin = uniform_kick(push.lin_vel_m_s), ang = uniform_kick(push.ang_vel_rad_s);
    const Quaterniond q = Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
    const Vector3d ang_b = q.conjugate() * ang;  // the free joint's angular velocity is in the pelvis frame
    for (int k = 0; k < 3; ++k) {
      d->qvel[k] += lin[k];
      d->qvel[3 + k] += ang_b[k];
    }
    std::uniform_real_distribution<double> interval(push.interval_s[0], push.interval_s[1]);
    next_push_s_ = robot_.time_s() + interval(rng_);
    ++pushes_;
  }
  // the reference frame the observation showed (the policy service has only that one too)
  const auto& q_ref = ref_->motion.joint_pos[static_cast<std::size_t>(frame_)];
  unitree_hg::msg::LowCmd cmd;
  cmd.mode_machine = g1::kModeMachine29Dof;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    auto& mc = cmd.motor_cmd[j];
    mc.mode = 1;
    mc.q = static_cast<float>(
        control::action_to_target(options_.action_rule, j, action_[j], q_ref[static_cast<Eigen::Index>(j)]));
    mc.kp = static_cast<float>(g1::training_kp(j));
    mc.kd = static_cast<float>(g1::training_kd(j));
  }
  robot::seal(cmd);
  robot_.apply(cmd);
  const int target = std::min(frame_ + 1, num_frames() - 1);
  if (assist_) assist_->set_follow(object_follow());
  for (int k = 0; k < control::kDecimation; ++k) {
    if (options_.root_assist > 0) apply_root_assist(target);
    if (assist_) {
      const auto gt = robot_.ground_truth();
      // the trajectory runs on the reference's clock (episodes restart anywhere in the clip)
      const double t_ref = (frame_ + static_cast<double>(k) / control::kDecimation) / ref_->motion.fps;
      namespace contact = control::contact;
      const bool left_on = gt.contacts[contact::label_index(contact::kLeftWrist, contact::kObject)] != 0;
      const bool right_on = gt.contacts[contact::label_index(contact::kRightWrist, contact::kObject)] != 0;
      assist_->apply(robot_.model(), robot_.mutable_data(), t_ref, left_on, right_on, SimRobot::kTimestep_s);
    }
    robot_.step();
  }
  frame_ = std::min(frame_ + 1, num_frames() - 1);
  return evaluate(action_);
}

StepResult TrackingEnv::score_reference(int frame) {
  frame_ = std::clamp(frame, 0, num_frames() - 1);
  set_state_from_reference(frame_);
  return evaluate(action_);
}

StepResult TrackingEnv::score_pose(int frame, const motion::RobotMotion& pose, int pose_frame) {
  if (pose_frame < 0 || pose_frame >= pose.num_frames())
    throw std::invalid_argument("score_pose: no frame " + std::to_string(pose_frame));
  frame_ = std::clamp(frame, 0, num_frames() - 1);
  mjData* d = robot_.mutable_data();
  set_qpos(robot_.model(), d, pose, pose_frame);
  mju_zero(d->qvel, robot_.model()->nv);
  robot_.refresh();
  return evaluate(action_);
}

StepResult TrackingEnv::evaluate(std::span<const float> action) {
  const mjModel* m = robot_.model();
  const mjData* d = robot_.data();
  const auto f = static_cast<std::size_t>(frame_);
  StepResult out;

  // robot state
  control::RobotState s;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    s.q[static_cast<Eigen::Index>(j)] = d->qpos[m->jnt_qposadr[j + 1]];
    s.dq[static_cast<Eigen::Index>(j)] = d->qvel[m->jnt_dofadr[j + 1]];
  }
  s.root_pos_w = Vector3d(d->qpos[0], d->qpos[1], d->qpos[2]);
  s.root_quat_w = Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
  s.root_lin_vel_w = Vector3d(d->qvel[0], d->qvel[1], d->qvel[2]);
  s.root_ang_vel_b = Vector3d(d->qvel[3], d->qvel[4], d->qvel[5]);
  const Vector3d ref_p = ref_->motion.root_pos_w[f];
  const Quaterniond ref_q = ref_->motion.root_quat_w[f];

  // tracking terms
  auto track = [&](int term, double err2) {
    const RewardSpec& spec = kRewardSpecs[static_cast<std::size_t>(term)];
    out.terms[static_cast<std::size_t>(term)] = spec.weight * std::exp(-err2 / (spec.sigma * spec.sigma));
  };
  const double root_ori = angle_between(s.root_quat_w, ref_q);
  track(kRootOrientation, root_ori * root_ori);
  track(kRootPosition, (s.root_pos_w - ref_p).squaredNorm());
  // Bodies are compared in the world frame against the reference's bodies moved to the robot's
  // anchor (the pelvis) in x, y and yaw only, the reference's height kept (BeyondMimic's
  // commands.py rule): a robot that leans or sinks is scored for it, one that is merely
  // displaced or turned is not (the root terms score that).
  const Quaterniond to_robot = control::heading(s.root_quat_w * ref_q.conjugate());
  const Vector3d anchor(s.root_pos_w.x(), s.root_pos_w.y(), ref_p.z());
  const Quaterniond robot_heading = control::heading(s.root_quat_w);
  double pos2 = 0, ori2 = 0, lin2 = 0, ang2 = 0;
  std::size_t priv = 4;  // root velocity and height error first (below)
  for (std::size_t i = 0; i < tracked_bodies_.size(); ++i) {
    const int b = tracked_bodies_[i];
    const auto rb = static_cast<std::size_t>(tracked_ref_index_[i]);
    const Vector3d p(d->xpos + 3 * b);
    const Quaterniond q(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
    const Vector3d error = p - (anchor + to_robot * (ref_->bodies.pos_w[f][rb] - ref_p));
    pos2 += error.squaredNorm();
    const Vector3d error_h = robot_heading.conjugate() * error;  // the critic sees it in the heading frame
    for (int k = 0; k < 3; ++k) privileged_[priv++] = static_cast<float>(error_h[k]);
    const double a = angle_between(q, to_robot * ref_->bodies.quat_w[f][rb]);
    ori2 += a * a;
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0);  // [angular, linear] at the body's centre of mass, world frame
    const Vector3d omega(vel[0], vel[1], vel[2]);
    // the reference's velocities are of the body origin (xpos), not of its centre of mass (xipos)
    const Vector3d v_origin = Vector3d(vel[3], vel[4], vel[5]) + omega.cross(p - Vector3d(d->xipos + 3 * b));
    lin2 += (v_origin - ref_->bodies.lin_vel_w[f][rb]).squaredNorm();
    ang2 += (omega - ref_->bodies.ang_vel_w[f][rb]).squaredNorm();
  }
  const double nb = static_cast<double>(tracked_bodies_.size());
  track(kBodyPosition, pos2 / nb);
  track(kBodyOrientation, ori2 / nb);
  track(kBodyLinVel, lin2 / nb);
  track(kBodyAngVel, ang2 / nb);
  track(kJointPosition, (s.q - ref_->motion.joint_pos[f]).squaredNorm() / static_cast<double>(g1::kNumJoints));

  // contact terms, over the labels that ask for a contact
  const auto gt = robot_.ground_truth();
  const double dt = control::kDecimation * SimRobot::kTimestep_s;
  int wanted = 0, made = 0;
  double duration = 0;
  for (std::size_t i = 0; i < control::kNumLabels; ++i) {
    const bool in_contact = gt.contacts[i] != 0;
    contact_time_s_[i] = in_contact ? contact_time_s_[i] + dt : 0.0;
    if (!ref_->labels[f][i]) {
      missing_time_s_[i] = label_time_s_[i] = 0;
      continue;
    }
    ++wanted;
    made += in_contact;
    duration += std::min(contact_time_s_[i], 0.5) / 0.5;
    label_time_s_[i] += dt;
    const double window = options_.contact_window_s(control::contact::link_of(i));
    missing_time_s_[i] = in_contact || label_time_s_[i] <= window ? 0.0 : missing_time_s_[i] + dt;
    if (window > 0 && missing_time_s_[i] > window) out.termination = Termination::kContactMismatch;
  }
  if (wanted > 0) {
    out.terms[kContactCorrect] = kRewardSpecs[kContactCorrect].weight * made / wanted;
    out.terms[kContactDuration] = kRewardSpecs[kContactDuration].weight * duration / wanted;
  }

  // penalties
  double rate = 0;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j)
    rate += (action[j] - previous_action_[j]) * (action[j] - previous_action_[j]);
  out.terms[kActionRate] = kRewardSpecs[kActionRate].weight * rate;
  double beyond = 0;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    const auto [mid, half] = soft_range(j, options_.soft_limit_factor);
    beyond += std::max(0.0, std::abs(s.q[static_cast<Eigen::Index>(j)] - mid) - half);
  }
  out.terms[kJointLimit] = kRewardSpecs[kJointLimit].weight * beyond;
  // the pelvis may touch what its own label asks for (a seat); ankles and wrists always may
  const bool pelvis_labelled = ref_->labels[f][8] || ref_->labels[f][9];
  int undesired = 0;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    for (int g : {con.geom1, con.geom2}) {
      const int b = m->geom_bodyid[g];
      if (m->body_rootid[b] != m->body_rootid[tracked_bodies_[0]]) continue;  // not the robot
      if (contact_allowed_[static_cast<std::size_t>(b)] || (b == pelvis_ && pelvis_labelled)) continue;
      mjtNum force[6];
      mj_contactForce(m, d, c, force);
      if (std::abs(force[0]) > options_.undesired_contact_n) ++undesired;
    }
  }
  out.terms[kUndesiredContacts] = kRewardSpecs[kUndesiredContacts].weight * undesired;
  for (double t : out.terms) out.reward += t;

  // terminations: fall (root height, tilt, end-effector height), then time-out
  const Vector3d g_robot = s.root_quat_w.conjugate() * Vector3d(0, 0, -1);
  const Vector3d g_ref = ref_q.conjugate() * Vector3d(0, 0, -1);
  if (std::abs(s.root_pos_w.z() - ref_p.z()) > options_.fall_height_error_m) {
    out.fall_rule = "root height";
  } else if ((g_robot - g_ref).norm() > options_.fall_tilt) {
    out.fall_rule = "tilt";
  }
  constexpr std::array<std::pair<std::size_t, std::string_view>, 4> kEndEffectors{{{5, "left ankle height"},
                                                                                   {6, "right ankle height"},
                                                                                   {kLeftHand, "left wrist height"},
                                                                                   {kRightHand, "right wrist height"}}};
  for (const auto& [i, rule] : kEndEffectors) {
    const int b = tracked_bodies_[i];
    if (out.fall_rule.empty() &&
        std::abs(d->xpos[3 * b + 2] - ref_->bodies.pos_w[f][static_cast<std::size_t>(tracked_ref_index_[i])].z()) >
            options_.fall_height_error_m)
      out.fall_rule = rule;
  }
  const bool fell = !out.fall_rule.empty();
  const double drift = (s.root_pos_w - ref_p).head<2>().norm();
  if (fell) {
    out.termination = Termination::kFall;
  } else if (options_.max_root_drift_m > 0 && drift > options_.max_root_drift_m) {
    out.termination = Termination::kDrift;
  } else if (out.termination == Termination::kNone && frame_ >= num_frames() - 1) {
    out.termination = Termination::kTimeOut;
  }

  const Vector3d v_b = s.root_quat_w.conjugate() * s.root_lin_vel_w;
  for (int k = 0; k < 3; ++k) privileged_[static_cast<std::size_t>(k)] = static_cast<float>(v_b[k]);
  privileged_[3] = static_cast<float>(s.root_pos_w.z() - ref_p.z());
  for (std::size_t i = 0; i < control::kNumLabels; ++i) privileged_[priv++] = static_cast<float>(gt.contacts[i] != 0);
  privileged_[priv++] = static_cast<float>(floor_friction());
  // the object (zeros without one): where it is from the hands' midpoint and from where the magic
  // force holds it, its velocity (heading frame) and whether the force has let go
  if (assist_) {
    const int o = assist_->body();
    const Vector3d p(d->xpos + 3 * o);
    const Vector3d hands = 0.5 * (Vector3d(d->xpos + 3 * tracked_bodies_[kLeftHand]) +
                                  Vector3d(d->xpos + 3 * tracked_bodies_[kRightHand]));
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_BODY, o, vel, 0);
    const double t = frame_ / ref_->motion.fps;
    for (const Vector3d& v :
         {Vector3d(p - hands), Vector3d(p - assist_->target_position(t)), Vector3d(vel[3], vel[4], vel[5])}) {
      const Vector3d v_h = robot_heading.conjugate() * v;
      for (int k = 0; k < 3; ++k) privileged_[priv++] = static_cast<float>(v_h[k]);
    }
    privileged_[priv++] = assist_->released() ? 1.0f : 0.0f;
  }

  // observation for the new state
  const msg::ReferenceFrame& ref = ref_->frames[f];
  if (!control::build_observation(layout_, options_.ablation, s, ref, action_, observation_)) {
    out.termination = Termination::kFall;  // a non-finite state: the simulation diverged
  }
  if (!unablated_.empty())
    control::build_observation(unablated_layout_, control::Ablation{}, s, ref, action_, unablated_);
  return out;
}

}  // namespace scenebot::sim
