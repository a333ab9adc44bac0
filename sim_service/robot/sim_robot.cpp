#include "scenebot/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/robot/crc.hpp"

namespace scenebot::sim {
namespace {

namespace fs = std::filesystem;
namespace g1 = robot::g1;
namespace contact = control::contact;

std::string name_of(const mjModel* m, mjtObj type, int id) {
  const char* n = mj_id2name(m, type, id);
  return n != nullptr ? n : "<unnamed>";
}

[[noreturn]] void not_g1(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": not the SceneBot G1 (common/assets/g1.xml): " + what);
}

int sensor_adr(const mjModel* m, const std::string& path, const char* name, mjtSensor type, int dim) {
  const int id = mj_name2id(m, mjOBJ_SENSOR, name);
  if (id < 0) not_g1(path, std::string("no sensor '") + name + "'");
  if (m->sensor_type[id] != type || m->sensor_dim[id] != dim) {
    not_g1(path, std::string("sensor '") + name + "' has the wrong type");
  }
  return m->sensor_adr[id];
}

bool finite(float v) { return std::isfinite(v); }

// Roll, pitch, yaw (Z-Y-X Euler, as Unitree's IMUState_.rpy) of a unit quaternion w x y z.
std::array<float, 3> rpy_of(const double* q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return {static_cast<float>(roll), static_cast<float>(pitch), static_cast<float>(yaw)};
}

}  // namespace

std::string SimRobot::resolve_scene(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const fs::path xml = fs::path(path) / "scene.xml";
    if (!fs::is_regular_file(xml, ec)) throw std::runtime_error(path + ": scene folder without scene.xml");
    return xml.string();
  }
  if (!fs::is_regular_file(path, ec))
    throw std::runtime_error(path + ": no such scene (a folder with scene.xml, or an .xml file)");
  return path;
}

SimRobot::SimRobot(const std::string& scene, SimRobotOptions options)
    : scene_path_(resolve_scene(scene)), options_(std::move(options)), model_(load_model(scene_path_)) {
  check_model();
  data_ = make_data(model_.get(), "default");
  if (options_.start_pose) {
    const auto& [x, y, yaw] = *options_.start_pose;
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw))
      throw std::invalid_argument("start pose: not finite");
    mjtNum* q = data_->qpos;  // free joint: position, quaternion wxyz
    const mjtNum turn[4] = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
    mjtNum rotated[4];
    mju_mulQuat(rotated, turn, q + 3);
    q[0] = x;
    q[1] = y;
    mju_copy4(q + 3, rotated);
    mj_forward(model_.get(), data_.get());
  }
  imu_rng_.seed(options_.imu.seed);
  for (auto& b : imu_bias_) {
    std::uniform_real_distribution<double> g(-options_.imu.gyro_bias_rad_s, options_.imu.gyro_bias_rad_s);
    std::uniform_real_distribution<double> a(-options_.imu.accel_bias_m_s2, options_.imu.accel_bias_m_s2);
    for (int k = 0; k < 3; ++k) b[static_cast<std::size_t>(k)] = g(imu_rng_);
    for (int k = 0; k < 3; ++k) b[static_cast<std::size_t>(3 + k)] = a(imu_rng_);
  }
  update_contacts();

  const auto& band = options_.band;
  if (band.enabled) {
    if (!(band.kp_n_per_m > 0) || !(band.kd_n_s_per_m >= 0) || !(band.kp_rot_nm_per_rad >= 0) ||
        !(band.kd_rot_nm_s_per_rad >= 0) || !std::isfinite(band.lift_m) || !(band.release_after_s >= 0) ||
        !std::isfinite(band.release_after_s)) {
      throw std::invalid_argument(
          "elastic band: kp must be > 0, kd, kp_rot, kd_rot, release_after_s >= 0, lift finite");
    }
    // anchor above the start, raised by the static sag of the robot's weight
    double robot_mass = 0;
    for (int b = 1; b < model_->nbody; ++b) {
      if (model_->body_rootid[b] == pelvis_body_) robot_mass += model_->body_mass[b];
    }
    const double g = mju_norm3(model_->opt.gravity);
    const double* q = data_->qpos;  // free joint first: position, quaternion wxyz
    band_anchor_w_ = {q[0], q[1], q[2] + robot_mass * g / band.kp_n_per_m + band.lift_m};
    band_anchor_quat_ = {q[3], q[4], q[5], q[6]};
    for (int k = 0; k < 6; ++k) {
      free_dof_damping_[k] = model_->dof_damping[k];
      model_->dof_damping[k] += k < 3 ? band.kd_n_s_per_m : band.kd_rot_nm_s_per_rad;
    }
    band_engaged_ = true;
  }
}

void SimRobot::check_model() {
  const mjModel* m = model_.get();
  const std::string& path = scene_path_;
  if (m->njnt < static_cast<int>(g1::kNumJoints) + 1) {
    not_g1(path, std::to_string(m->njnt) + " joints, expected a free joint and " + std::to_string(g1::kNumJoints) +
                     " hinges");
  }
  pelvis_body_ = mj_name2id(m, mjOBJ_BODY, std::string(g1::kPelvis).c_str());
  if (m->jnt_type[0] != mjJNT_FREE || pelvis_body_ < 0 || m->jnt_bodyid[0] != pelvis_body_ ||
      m->body_parentid[pelvis_body_] != 0) {
    not_g1(path, "joint 0 must be the free joint of the top-level body 'pelvis'");
  }
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const int j = static_cast<int>(i) + 1;
    const std::string expected = std::string(g1::kJoints[i].name) + "_joint";
    const std::string actual = name_of(m, mjOBJ_JOINT, j);
    if (actual != expected || m->jnt_type[j] != mjJNT_HINGE) {
      not_g1(path, "joint " + std::to_string(j) + " is '" + actual + "', expected the hinge '" + expected +
                       "' (motor " + std::to_string(i) + ")");
    }
    qpos_adr_[i] = m->jnt_qposadr[j];
    dof_adr_[i] = m->jnt_dofadr[j];
  }
  if (m->nu < static_cast<int>(g1::kNumJoints)) {
    not_g1(path, std::to_string(m->nu) + " actuators, expected " + std::to_string(g1::kNumJoints) + " motors first");
  }
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const int a = static_cast<int>(i);
    const bool motor = m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == a + 1 &&
                       m->actuator_dyntype[a] == mjDYN_NONE && m->actuator_gaintype[a] == mjGAIN_FIXED &&
                       m->actuator_gainprm[mjNGAIN * a] == 1.0 && m->actuator_biastype[a] == mjBIAS_NONE &&
                       m->actuator_gear[6 * a] == 1.0;
    if (!motor) {
      not_g1(path, "actuator " + std::to_string(a) + " ('" + name_of(m, mjOBJ_ACTUATOR, a) +
                       "') is not a gear-1 torque motor on joint '" + std::string(g1::kJoints[i].name) + "_joint'");
    }
    const double effort = g1::kJoints[i].effort_nm;
    if (m->actuator_ctrllimited[a] && (m->actuator_ctrlrange[2 * a + 1] < effort * (1 - 1e-6) ||
                                       m->actuator_ctrlrange[2 * a] > -effort * (1 - 1e-6))) {
      not_g1(path, "actuator '" + name_of(m, mjOBJ_ACTUATOR, a) + "' ctrlrange is narrower than the effort limit " +
                       std::to_string(effort) + " N m");
    }
  }
  pelvis_imu_ = {sensor_adr(m, path, "imu_pelvis_quat", mjSENS_FRAMEQUAT, 4),
                 sensor_adr(m, path, "imu_pelvis_gyro", mjSENS_GYRO, 3),
                 sensor_adr(m, path, "imu_pelvis_acc", mjSENS_ACCELEROMETER, 3)};
  torso_imu_ = {sensor_adr(m, path, "imu_torso_quat", mjSENS_FRAMEQUAT, 4),
                sensor_adr(m, path, "imu_torso_gyro", mjSENS_GYRO, 3),
                sensor_adr(m, path, "imu_torso_acc", mjSENS_ACCELEROMETER, 3)};
  static_assert(std::tuple_size_v<decltype(key_link_body_)> == contact::kNumLinks);
  for (int k = 0; k < contact::kNumLinks; ++k) {
    const std::string body(contact::body_name(static_cast<contact::Link>(k)));
    key_link_body_[static_cast<std::size_t>(k)] = mj_name2id(m, mjOBJ_BODY, body.c_str());
    if (key_link_body_[static_cast<std::size_t>(k)] < 0) not_g1(path, "no body '" + body + "'");
  }
  object_body_ = mj_name2id(m, mjOBJ_BODY, "object");
  if (std::fabs(m->opt.timestep - kTimestep_s) > 1e-12) {
    not_g1(path, "timestep " + std::to_string(m->opt.timestep) + " s, the controller interface needs 0.005 s");
  }
}

CommandVerdict SimRobot::check(const unitree_hg::msg::LowCmd& cmd) {
  if (!robot::crc_ok(cmd)) return CommandVerdict::kBadCrc;
  // every motor of the 29-DoF robot, enabled or not: a NaN anywhere means a broken sender
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const auto& c = cmd.motor_cmd[i];
    if (!finite(c.q) || !finite(c.dq) || !finite(c.tau) || !finite(c.kp) || !finite(c.kd) || c.kp < 0 || c.kd < 0) {
      return CommandVerdict::kBadValue;
    }
  }
  return CommandVerdict::kApplied;
}

CommandVerdict SimRobot::apply(const unitree_hg::msg::LowCmd& cmd) {
  ++counts_.received;
  const CommandVerdict verdict = check(cmd);
  switch (verdict) {
    case CommandVerdict::kBadCrc:
      ++counts_.bad_crc;
      return verdict;
    case CommandVerdict::kBadValue:
      ++counts_.bad_value;
      return verdict;
    case CommandVerdict::kApplied:
      break;
  }
  ++counts_.applied;
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const auto& c = cmd.motor_cmd[i];
    motor_mode_[i] = c.mode;
    targets_[i] = {c.mode == 1, c.q, c.dq, c.tau, c.kp, c.kd};
  }
  return verdict;
}

void SimRobot::step() {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  // motor drivers: PD on this step's state (mj_step1 of the previous step, or mj_forward at start)
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const MotorTarget& t = targets_[i];
    double tau = 0;
    if (t.enabled) {
      tau = t.tau + t.kp * (t.q - d->qpos[qpos_adr_[i]]) + t.kd * (t.dq - d->qvel[dof_adr_[i]]);
      tau = std::clamp(tau, -g1::kJoints[i].effort_nm, g1::kJoints[i].effort_nm);
    }
    d->ctrl[i] = tau;
  }
  if (band_engaged_ && options_.band.release_after_s > 0 && d->time >= options_.band.release_after_s) release_band();
  if (band_engaged_) apply_band();
  // split step: after integrating, recompute positions, velocities and their sensors for the new
  // state, so low_state() reports the state the next command will act on (the accelerometer keeps
  // the acceleration of the step just taken)
  mj_step2(m, d);
  update_contacts();  // contact forces are only consistent with the contact list here
  mj_step1(m, d);
  check_capacity();
}

void SimRobot::refresh() {
  mj_forward(model_.get(), data_.get());
  check_capacity();
  update_contacts();
}

void SimRobot::check_capacity() const {
  // past njmax MuJoCo drops every constraint of the step (the robot falls through the floor),
  // past nconmax the extra contacts: physics that is wrong without an error, so stop here
  const mjData* d = data_.get();
  const mjModel* m = model_.get();
  if (d->warning[mjWARN_CNSTRFULL].number > 0 || d->warning[mjWARN_CONTACTFULL].number > 0) {
    throw std::runtime_error(scene_path_ + ": at " + std::to_string(d->time) + " s the scene needs more than its " +
                             (d->warning[mjWARN_CNSTRFULL].number > 0
                                  ? "njmax=" + std::to_string(m->njmax) + " constraint rows"
                                  : "nconmax=" + std::to_string(m->nconmax) + " contacts") +
                             " (MuJoCo dropped them): raise <size> in the scene or in common/assets/g1.xml");
  }
}

void SimRobot::copy_state_from(const SimRobot& other) {
  if (this == &other) return;
  const mjModel* a = model_.get();
  const mjModel* b = other.model_.get();
  if (a->nq != b->nq || a->nv != b->nv || a->nu != b->nu || a->na != b->na || a->nbody != b->nbody ||
      a->ngeom != b->ngeom || a->nmocap != b->nmocap || a->nsensordata != b->nsensordata) {
    throw std::invalid_argument("SimRobot::copy_state_from: " + other.scene_path_ + " is not the same model as " +
                                scene_path_);
  }
  mj_copyData(data_.get(), a, other.data_.get());
  targets_ = other.targets_;
  motor_mode_ = other.motor_mode_;
  imu_bias_ = other.imu_bias_;
  imu_rng_ = other.imu_rng_;
  band_engaged_ = other.band_engaged_;
  band_anchor_w_ = other.band_anchor_w_;
  band_anchor_quat_ = other.band_anchor_quat_;
  contacts_ = other.contacts_;
  contact_force_n_ = other.contact_force_n_;
  // the free joint's damping is part of the model (the band sets it while engaged)
  for (int i = 0; i < 6; ++i) model_->dof_damping[i] = other.model_->dof_damping[i];
}

void SimRobot::update_contacts() {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  contacts_ = {};
  contact_force_n_ = {};
  // contact labels (contact_labels.hpp): terrain is what is welded to the world, anything else the object
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    const int b1 = m->geom_bodyid[con.geom1];
    const int b2 = m->geom_bodyid[con.geom2];
    const bool robot1 = m->body_rootid[b1] == pelvis_body_;
    const bool robot2 = m->body_rootid[b2] == pelvis_body_;
    if (robot1 == robot2) continue;  // robot-robot (off in our model) or scene-scene
    const int link_body = robot1 ? b1 : b2;
    const int scene_body = robot1 ? b2 : b1;
    const auto it = std::find(key_link_body_.begin(), key_link_body_.end(), link_body);
    if (it == key_link_body_.end()) continue;
    const auto index = contact::label_index(static_cast<contact::Link>(it - key_link_body_.begin()),
                                            m->body_weldid[scene_body] == 0 ? contact::kTerrain : contact::kObject);
    double force[6];
    mj_contactForce(m, d, c, force);
    contacts_[index] = 1;
    contact_force_n_[index] += static_cast<float>(std::fabs(force[0]));
  }
}

void SimRobot::apply_band() {
  mjData* d = data_.get();
  // free joint: translational dofs take a world force at the pelvis origin, rotational ones a torque
  // in the pelvis frame; the damping is in dof_damping (implicit)
  const double* q = d->qpos;
  double* f = d->qfrc_applied;
  for (int k = 0; k < 3; ++k) f[k] = options_.band.kp_n_per_m * (band_anchor_w_[k] - q[k]);
  double err_b[3];
  mju_subQuat(err_b, band_anchor_quat_.data(), q + 3);  // q * exp(err_b) = anchor
  for (int k = 0; k < 3; ++k) f[3 + k] = options_.band.kp_rot_nm_per_rad * err_b[k];
}

void SimRobot::release_band() {
  if (!band_engaged_) return;
  band_engaged_ = false;
  mju_zero(data_->qfrc_applied, 6);
  for (int k = 0; k < 6; ++k) model_->dof_damping[k] = free_dof_damping_[k];
}

unitree_hg::msg::IMUState SimRobot::read_imu(const ImuSensors& imu) const {
  const double* s = data_->sensordata;
  unitree_hg::msg::IMUState out{};
  const ImuNoise& noise = options_.imu;
  const auto& bias = imu_bias_[&imu == &pelvis_imu_ ? 0 : 1];
  std::normal_distribution<double> gyro(0.0, noise.gyro_noise_rad_s > 0 ? noise.gyro_noise_rad_s : 1.0);
  std::normal_distribution<double> acc(0.0, noise.accel_noise_m_s2 > 0 ? noise.accel_noise_m_s2 : 1.0);
  for (int k = 0; k < 4; ++k) out.quaternion[k] = static_cast<float>(s[imu.quat + k]);
  for (int k = 0; k < 3; ++k) {
    const double gn = noise.gyro_noise_rad_s > 0 ? gyro(imu_rng_) : 0.0;
    const double an = noise.accel_noise_m_s2 > 0 ? acc(imu_rng_) : 0.0;
    out.gyroscope[k] = static_cast<float>(s[imu.gyro + k] + bias[static_cast<std::size_t>(k)] + gn);
    out.accelerometer[k] = static_cast<float>(s[imu.acc + k] + bias[static_cast<std::size_t>(3 + k)] + an);
  }
  out.rpy = rpy_of(s + imu.quat);
  out.temperature = 25;  // deg C, not modelled
  return out;
}

unitree_hg::msg::LowState SimRobot::low_state() const {
  const mjData* d = data_.get();
  unitree_hg::msg::LowState s{};
  s.mode_pr = 0;  // PR: the model's ankles are serial pitch/roll joints
  s.mode_machine = g1::kModeMachine29Dof;
  s.tick = static_cast<std::uint32_t>(std::llround(d->time * 1000.0));
  s.imu_state = read_imu(pelvis_imu_);
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    auto& ms = s.motor_state[i];
    ms.mode = motor_mode_[i];
    ms.q = static_cast<float>(d->qpos[qpos_adr_[i]]);
    ms.dq = static_cast<float>(d->qvel[dof_adr_[i]]);
    ms.ddq = static_cast<float>(d->qacc[dof_adr_[i]]);
    ms.tau_est = static_cast<float>(d->ctrl[i]);
    ms.temperature = {25, 25};  // winding, casing: not modelled
  }
  robot::seal(s);
  return s;
}

unitree_hg::msg::IMUState SimRobot::torso_imu() const { return read_imu(torso_imu_); }

scenebot::msg::GroundTruth SimRobot::ground_truth() const {
  const mjData* d = data_.get();
  scenebot::msg::GroundTruth gt{};
  gt.stamp_ns = static_cast<std::uint64_t>(std::llround(d->time * 1e9));
  // free joint: qpos xyz + quat wxyz; qvel linear (world) + angular (body)
  for (int k = 0; k < 3; ++k) {
    gt.root_pos_w[k] = d->qpos[k];
    gt.root_lin_vel_w[k] = d->qvel[k];
    gt.root_ang_vel_b[k] = d->qvel[3 + k];
  }
  for (int k = 0; k < 4; ++k) gt.root_quat_wxyz[k] = d->qpos[3 + k];

  gt.contacts = contacts_;
  gt.contact_force_n = contact_force_n_;
  if (object_body_ >= 0) {
    for (int k = 0; k < 3; ++k) gt.object_pos_w[k] = d->xpos[3 * object_body_ + k];
    for (int k = 0; k < 4; ++k) gt.object_quat_wxyz[k] = d->xquat[4 * object_body_ + k];
  }
  return gt;
}

}  // namespace scenebot::sim
