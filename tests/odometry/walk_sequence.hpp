#pragma once
// A synthetic 30 s walk of the G1 for the odometry's tests and benchmark: the pelvis follows a
// scripted gait (stand, walk an ellipse with bob, sway, roll, pitch and a counter-rotating waist,
// step up onto a platform and down again) through a MuJoCo scene with our G1 in it. Played
// kinematically, no physics: every sensor reading is computed from the same trajectory, so the
// ground truth is exact.
//   - IMU at 200 Hz (the sim's rate) at the pelvis IMU site: gyroscope and specific force from the
//     trajectory's derivatives, with the sim's ImuNoise::typical() bias and white noise, as float;
//   - a LiDAR scan every 0.1 s, the sim's Livox pattern cast by its ray caster from the "lidar"
//     site, each point from the sensor pose at its own time (motion distortion, unlike scenebot-sim,
//     which holds the pose for the scan), plus Gaussian range noise;
//   - the waist angles (as LowState would carry them) for the LiDAR's extrinsic.

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "scenebot/odometry/lio_estimator.hpp"
#include "scenebot/sim/lidar.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/ray_caster.hpp"

namespace scenebot::odometry::testing {

struct WalkOptions {
  double duration_s = 30.0;
  double stand_s = 1.5;        ///< still at the start (the odometry averages its IMU then)
  double platform_m = 0.18;    ///< height of the platform stepped onto (0: none)
  bool enclosed = false;       ///< walls and a ceiling around the yard: every ray returns
  int points_per_scan = 20000;
  double range_noise_m = 0.02;  ///< 1 sigma, along the ray (MID-360: 2 cm at 10 m)
  bool imu_noise = true;        ///< the sim's ImuNoise::typical()
  /// true: the sensor pose of the scan's start for all its points, as scenebot-sim casts today
  bool hold_pose_per_scan = false;
  std::uint64_t seed = 7;
};

struct Truth {
  double t_s = 0;
  Eigen::Vector3d pos_w;
  Eigen::Quaterniond quat_w;
  Eigen::Vector3d lin_vel_w;
  Eigen::Vector3d ang_vel_b;
};

class WalkSequence {
 public:
  explicit WalkSequence(WalkOptions options = {});
  WalkSequence(const WalkSequence&) = delete;
  WalkSequence& operator=(const WalkSequence&) = delete;

  static constexpr double kImuDt_s = 0.005;
  static constexpr double kScanPeriod_s = 0.1;

  /// Every IMU sample over [0, duration], with the LiDAR extrinsic from g1_lidar_in_pelvis of the
  /// waist angles (what scenebot-odometry computes from LowState).
  const std::vector<ImuSample>& imu() const { return imu_; }
  /// Waist yaw, roll, pitch of each IMU sample.
  const std::vector<std::array<double, 3>>& waist() const { return waist_; }
  /// Scans k = 0 .. num_scans() - 1 start at k * 0.1 s.
  int num_scans() const;
  /// Casts scan k (a few ms).
  LidarScan scan(int k);
  /// The true pelvis state at t, in the sim's world.
  Truth truth(double t_s) const;
  /// The true state in the odometry's world frame (origin on the floor below the start pelvis,
  /// x axis along the start heading).
  Truth truth_in_odometry_world(double t_s) const;
  /// Pose of the "lidar" site in the world at t, from MuJoCo's kinematics.
  Eigen::Isometry3d lidar_pose_w(double t_s);
  /// Start pelvis height above the floor (m).
  double start_height_m() const;
  const mjModel* model() const { return model_.get(); }
  const WalkOptions& options() const { return options_; }
  /// The scene as MJCF (the G1 included as g1.xml).
  static std::string scene_xml(const WalkOptions& options);
  /// A fresh temporary folder holding scene.xml and a copy of g1.xml (a scene folder for SimRobot
  /// or `scenebot-sim --scene`); the caller removes it.
  static std::string write_scene_dir(const WalkOptions& options);

 private:
  struct Pose {
    Eigen::Vector3d pos;
    Eigen::Matrix3d rot;
    std::array<double, 3> waist;
  };
  Pose pose(double t) const;
  void set_kinematics(const Pose& p);

  WalkOptions options_;
  sim::ModelPtr model_;
  sim::DataPtr data_;
  int lidar_site_ = -1;
  Eigen::Vector3d imu_pos_p_;
  Eigen::Matrix3d imu_rot_p_;
  std::vector<ImuSample> imu_;
  std::vector<std::array<double, 3>> waist_;
  sim::LivoxPattern pattern_;
  std::unique_ptr<sim::RayCaster> caster_;
  Eigen::Isometry3d odom_in_sim_;
};

}  // namespace scenebot::odometry::testing
