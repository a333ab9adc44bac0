#pragma once
// The "magic force" (DESIGN.md): until the hands hold a reconstructed object in a force-closure
// grasp, a stabilising wrench keeps it on its reconstructed trajectory; once both hands have held
// it for `grasp_hold_s`, the force lets go for good and the object is the robot's to carry.
// The trajectory can be carried along with the robot (`set_follow`): a robot a few centimetres off
// its reference then finds the object where its own hands, not the reference's, reach for it.

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace scenebot::sim {

struct ObjectTrajectory {
  double fps = 50.0;
  std::vector<Eigen::Vector3d> pos_w;
  std::vector<Eigen::Quaterniond> quat_w;
  /// Reads a scene folder's object_trajectory.csv (frame,time_s,x,y,z,qw,qx,qy,qz,grasped): time_s
  /// strictly increasing (fps from the first two rows), quaternions within 1e-3 of unit norm
  /// (normalised). Throws std::runtime_error naming the file and line.
  static ObjectTrajectory read_csv(const std::string& path);
};

struct ObjectAssistGains {
  double kp_n_per_m = 2000.0;
  double kd_n_s_per_m = 100.0;
  double kp_nm_per_rad = 60.0;
  double kd_nm_s_per_rad = 6.0;
  double grasp_hold_s = 0.1;  ///< both hands on the object this long: released
};

class ObjectAssist final {
 public:
  /// `object_body`: the free body named "object" of a reconstructed scene.
  ObjectAssist(const mjModel* model, int object_body, ObjectTrajectory trajectory, ObjectAssistGains gains = {});

  /// Writes the wrench for time `t_s` into data->xfrc_applied of the object (zero once released).
  /// `left_hand_on`, `right_hand_on`: the key-link object contacts of the last step.
  void apply(const mjModel* model, mjData* data, double t_s, bool left_hand_on, bool right_hand_on, double dt_s);
  /// Where the reference's world lies in the robot's: from the next apply() on, the trajectory is
  /// this isometry applied to the file's (TrackingEnv passes the robot's root against the
  /// reference's in x, y and heading, as its body terms compare them). Identity = the file's.
  void set_follow(const Eigen::Isometry3d& reference_to_world) { follow_ = reference_to_world; }
  /// The trajectory's pose at `t_s`, moved by the follow.
  Eigen::Vector3d target_position(double t_s) const;
  Eigen::Quaterniond target_orientation(double t_s) const;
  bool released() const { return released_; }
  const ObjectTrajectory& trajectory() const { return traj_; }
  int body() const { return body_; }
  /// Puts the object on its trajectory at `t_s`, at rest (reference-state initialisation), and
  /// re-arms the force. The caller runs mj_forward (or SimRobot::refresh) after.
  void place(const mjModel* model, mjData* data, double t_s);
  /// Distance of the object from its (followed) trajectory at `t_s` (m).
  double position_error(const mjData* data, double t_s) const;

 private:
  int frame_at(double t_s) const;
  int body_;
  ObjectTrajectory traj_;
  ObjectAssistGains gains_;
  double mass_kg_;
  Eigen::Isometry3d follow_ = Eigen::Isometry3d::Identity();
  double held_s_ = 0;
  bool released_ = false;
};

}  // namespace scenebot::sim
