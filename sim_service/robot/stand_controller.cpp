#include "scenebot/sim/stand_controller.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace scenebot::sim {
namespace {

int require(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0)
    throw std::invalid_argument("G1 model: no " + std::string(type == mjOBJ_SITE ? "site" : "body/joint") + " named '" +
                                name + "'");
  return id;
}

constexpr int kLeftAnklePitch = 4, kLeftAnkleRoll = 5, kRightAnklePitch = 10, kRightAnkleRoll = 11;

}  // namespace

StandController::StandController(const mjModel* model, Gains gains)
    : gains_(gains),
      pelvis_body_(require(model, mjOBJ_BODY, std::string(robot::g1::kPelvis))),
      left_sole_site_(require(model, mjOBJ_SITE, "left_foot_site")),
      right_sole_site_(require(model, mjOBJ_SITE, "right_foot_site")) {
  if (model->nu < static_cast<int>(robot::g1::kNumJoints))
    throw std::invalid_argument("G1 model: fewer than 29 actuators");
  for (std::size_t i = 0; i < robot::g1::kNumJoints; ++i) {
    const int j = require(model, mjOBJ_JOINT, std::string(robot::g1::kJoints[i].name) + "_joint");
    qpos_adr_[i] = model->jnt_qposadr[j];
    dof_adr_[i] = model->jnt_dofadr[j];
  }
}

std::array<double, robot::g1::kNumJoints> StandController::targets(const mjModel* model, mjData* data) const {
  mj_subtreeVel(model, data);
  const double* l = data->site_xpos + 3 * left_sole_site_;
  const double* r = data->site_xpos + 3 * right_sole_site_;
  const double* com = data->subtree_com + 3 * pelvis_body_;
  const double* vel = data->subtree_linvel + 3 * pelvis_body_;
  const double ex = com[0] - 0.5 * (l[0] + r[0]);
  const double ey = com[1] - 0.5 * (l[1] + r[1]);
  const double pitch = gains_.com_p_rad_per_m * ex + gains_.com_d_rad_per_m_s * vel[0];
  const double roll = -(gains_.com_p_rad_per_m * ey + gains_.com_d_rad_per_m_s * vel[1]);

  std::array<double, robot::g1::kNumJoints> q{};
  for (std::size_t i = 0; i < robot::g1::kNumJoints; ++i) q[i] = robot::g1::kJoints[i].default_rad;
  q[kLeftAnklePitch] += pitch;
  q[kRightAnklePitch] += pitch;
  q[kLeftAnkleRoll] += roll;
  q[kRightAnkleRoll] += roll;
  return q;
}

void StandController::apply(const mjModel* model, mjData* data) const {
  const auto q_star = targets(model, data);
  for (std::size_t i = 0; i < robot::g1::kNumJoints; ++i) {
    const auto& j = robot::g1::kJoints[i];
    const double tau = j.hold_kp * (q_star[i] - data->qpos[qpos_adr_[i]]) - j.hold_kd * data->qvel[dof_adr_[i]];
    data->ctrl[i] = std::clamp(tau, -j.effort_nm, j.effort_nm);
  }
}

}  // namespace scenebot::sim
