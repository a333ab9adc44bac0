#pragma once
// Keeps the G1 standing in its default pose without a learned policy: joint PD with Unitree's
// stiff rl_gym hold gains, plus a balance term on the ankle targets. Plain PD falls: the G1 is an
// inverted pendulum on its ankles (2 x 40 N*m/rad against m g h ~ 230 N*m/rad, DESIGN.md). The
// balance term is a PD on the horizontal centre of mass relative to the middle of the two soles:
//   q*_ankle_pitch = q_default + kp_com * e_x + kd_com * v_x
//   q*_ankle_roll  = q_default - kp_com * e_y - kd_com * v_y
// which raises the effective ankle stiffness to about kp (1 + kp_com h). Used by tests, the demo,
// and as the policy stand-in until a trained standing policy exists.

#include <array>
#include <mujoco/mujoco.h>

#include "scenebot/robot/g1.hpp"

namespace scenebot::sim {

/// Balance-term gains: ankle target offset per metre of CoM error and per m/s of CoM velocity.
struct StandGains {
  double com_p_rad_per_m = 15.0;
  double com_d_rad_per_m_s = 2.0;
};

class StandController final {
 public:
  using Gains = StandGains;

  /// Looks up the bodies and sites it needs; throws std::invalid_argument naming a missing one.
  explicit StandController(const mjModel* model, Gains gains = {});

  /// Joint targets (rad, motor order) for the current state; needs a forward pass done on `data`.
  std::array<double, robot::g1::kNumJoints> targets(const mjModel* model, mjData* data) const;
  /// Writes clamped PD torques for targets() into data->ctrl (motor actuators, gear 1).
  void apply(const mjModel* model, mjData* data) const;

 private:
  Gains gains_;
  int pelvis_body_;
  int left_sole_site_;
  int right_sole_site_;
  int qpos_adr_[robot::g1::kNumJoints];
  int dof_adr_[robot::g1::kNumJoints];
};

}  // namespace scenebot::sim
