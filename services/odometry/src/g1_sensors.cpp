#include "scenebot/odometry/g1_sensors.hpp"

namespace scenebot::odometry {
namespace {

// common/assets/g1.xml: <site name="imu_pelvis" pos="0.04525 0 -0.08339"/> on the pelvis
const Eigen::Vector3d kImuInPelvis(0.04525, 0.0, -0.08339);
// <body name="waist_roll_link" pos="-0.0039635 0 0.044"> in waist_yaw_link (itself at the pelvis origin)
const Eigen::Vector3d kWaistRollLinkPos(-0.0039635, 0.0, 0.044);
// <site name="lidar" pos="0.0002835 0.00003 0.41618" quat="0.999799 0 0.020069 0"/> on torso_link
const Eigen::Vector3d kLidarInTorso(0.0002835, 0.00003, 0.41618);
const Eigen::Quaterniond kLidarQuatInTorso(0.999799, 0.0, 0.020069, 0.0);

}  // namespace

Eigen::Isometry3d g1_imu_in_pelvis() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = kImuInPelvis;
  return t;
}

Eigen::Isometry3d g1_lidar_in_pelvis(double waist_yaw_rad, double waist_roll_rad, double waist_pitch_rad) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(waist_yaw_rad, Eigen::Vector3d::UnitZ()));
  t.translate(kWaistRollLinkPos);
  t.rotate(Eigen::AngleAxisd(waist_roll_rad, Eigen::Vector3d::UnitX()));
  t.rotate(Eigen::AngleAxisd(waist_pitch_rad, Eigen::Vector3d::UnitY()));
  t.translate(kLidarInTorso);
  t.rotate(kLidarQuatInTorso.normalized());
  return t;
}

Eigen::Isometry3d g1_lidar_in_pelvis_default() { return g1_lidar_in_pelvis(0.0, 0.0, 0.0); }

}  // namespace scenebot::odometry
