#include "scenebot/sim/object_assist.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace scenebot::sim {

ObjectTrajectory ObjectTrajectory::read_csv(const std::string& path) {
  // quaternions within this of unit norm are normalised (the file holds 6 digits); beyond it, refused
  constexpr double kUnitTolerance = 1e-3;
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  ObjectTrajectory t;
  std::string line;
  int lineno = 0;
  double first_time = 0, last_time = 0;
  auto fail = [&](const std::string& why) {
    throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::array<double, 10> v{};
    for (std::size_t k = 0; k < v.size(); ++k) {
      char comma = ',';
      if (!(ss >> v[k]) || (k + 1 < v.size() && (!(ss >> comma) || comma != ','))) {
        fail("expected 10 comma-separated numbers (frame,time_s,x,y,z,qw,qx,qy,qz,grasped)");
      }
      if (!std::isfinite(v[k])) fail("not a finite number");
    }
    if (!(ss >> std::ws).eof()) fail("more than 10 columns");
    // ObjectAssist picks rows by time * fps: times must increase, and the first step gives the rate
    const double time = v[1];
    if (!t.pos_w.empty() && !(time > last_time)) {
      fail("time_s " + std::to_string(time) + " does not follow the previous row's " + std::to_string(last_time));
    }
    if (t.pos_w.size() == 1) {
      t.fps = 1.0 / (time - first_time);
      if (!std::isfinite(t.fps)) fail("time_s step from the first row too small for a frame rate");
    }
    if (t.pos_w.empty()) first_time = time;
    last_time = time;
    const Eigen::Quaterniond q(v[5], v[6], v[7], v[8]);
    if (!(std::abs(q.norm() - 1.0) <= kUnitTolerance))
      fail("quaternion norm " + std::to_string(q.norm()) + " is not 1");
    t.pos_w.emplace_back(v[2], v[3], v[4]);
    t.quat_w.push_back(q.normalized());
  }
  if (t.pos_w.empty()) throw std::runtime_error(path + ": no trajectory rows");
  return t;
}

ObjectAssist::ObjectAssist(const mjModel* model, int object_body, ObjectTrajectory trajectory, ObjectAssistGains gains)
    : body_(object_body), traj_(std::move(trajectory)), gains_(gains) {
  if (object_body <= 0 || object_body >= model->nbody) throw std::invalid_argument("ObjectAssist: no such body");
  if (traj_.pos_w.empty()) throw std::invalid_argument("ObjectAssist: empty trajectory");
  mass_kg_ = model->body_subtreemass[object_body];
}

int ObjectAssist::frame_at(double t_s) const {
  return std::clamp(static_cast<int>(std::lround(t_s * traj_.fps)), 0, static_cast<int>(traj_.pos_w.size()) - 1);
}

void ObjectAssist::place(const mjModel* m, mjData* d, double t_s) {
  const int jnt = m->body_jntadr[body_];
  if (jnt < 0 || m->jnt_type[jnt] != mjJNT_FREE)
    throw std::invalid_argument("ObjectAssist: the object has no free joint");
  const Eigen::Vector3d p = target_position(t_s);
  const Eigen::Quaterniond r = target_orientation(t_s);
  double* q = d->qpos + m->jnt_qposadr[jnt];
  for (int k = 0; k < 3; ++k) q[k] = p[k];
  q[3] = r.w();
  q[4] = r.x();
  q[5] = r.y();
  q[6] = r.z();
  for (int k = 0; k < 6; ++k) d->qvel[m->jnt_dofadr[jnt] + k] = 0;
  released_ = false;
  held_s_ = 0;
}

Eigen::Vector3d ObjectAssist::target_position(double t_s) const {
  return follow_ * traj_.pos_w[static_cast<std::size_t>(frame_at(t_s))];
}

Eigen::Quaterniond ObjectAssist::target_orientation(double t_s) const {
  return Eigen::Quaterniond(follow_.rotation()) * traj_.quat_w[static_cast<std::size_t>(frame_at(t_s))];
}

double ObjectAssist::position_error(const mjData* d, double t_s) const {
  return (Eigen::Vector3d(d->xpos + 3 * body_) - target_position(t_s)).norm();
}

void ObjectAssist::apply(const mjModel* m, mjData* d, double t_s, bool left_hand_on, bool right_hand_on, double dt_s) {
  double* wrench = d->xfrc_applied + 6 * body_;
  held_s_ = (left_hand_on && right_hand_on) ? held_s_ + dt_s : 0.0;
  if (held_s_ >= gains_.grasp_hold_s) released_ = true;
  if (released_) {
    for (int k = 0; k < 6; ++k) wrench[k] = 0;
    return;
  }
  const auto f = static_cast<std::size_t>(frame_at(t_s));
  const auto f2 = std::min(f + 1, traj_.pos_w.size() - 1);
  const Eigen::Vector3d target = follow_ * traj_.pos_w[f];
  const Eigen::Vector3d target_vel = follow_.linear() * (traj_.pos_w[f2] - traj_.pos_w[f]) * traj_.fps;
  mjtNum vel[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, body_, vel, 0);  // [angular, linear] at the centre of mass, world
  const Eigen::Vector3d p(d->xipos + 3 * body_);
  const Eigen::Quaterniond q(d->xquat[4 * body_], d->xquat[4 * body_ + 1], d->xquat[4 * body_ + 2],
                             d->xquat[4 * body_ + 3]);
  const Eigen::Vector3d force = gains_.kp_n_per_m * (target - p) +
                                gains_.kd_n_s_per_m * (target_vel - Eigen::Vector3d(vel[3], vel[4], vel[5])) -
                                mass_kg_ * Eigen::Vector3d(m->opt.gravity[0], m->opt.gravity[1], m->opt.gravity[2]);
  Eigen::Quaterniond dq = Eigen::Quaterniond(follow_.rotation()) * traj_.quat_w[f] * q.conjugate();
  if (dq.w() < 0) dq.coeffs() = -dq.coeffs();
  const Eigen::AngleAxisd aa(dq);
  const Eigen::Vector3d torque =
      gains_.kp_nm_per_rad * aa.angle() * aa.axis() - gains_.kd_nm_s_per_rad * Eigen::Vector3d(vel[0], vel[1], vel[2]);
  for (int k = 0; k < 3; ++k) {
    wrench[k] = force[k];
    wrench[3 + k] = torque[k];
  }
}

}  // namespace scenebot::sim
