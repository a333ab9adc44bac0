#pragma once
// Where the G1's odometry sensors sit on the robot (common/assets/g1.xml): the pelvis IMU is fixed to
// the pelvis; the head LiDAR is on torso_link, three waist joints (yaw, roll, pitch: motors 12-14)
// above the pelvis, so its pose in the pelvis frame changes as the waist moves. Hand-written from
// the MJCF's numbers so the odometry links no MuJoCo; tests/odometry checks them against MuJoCo.

#include <Eigen/Geometry>

namespace scenebot::odometry {

/// Motor indices (Unitree order) of the waist joints between the pelvis and the LiDAR.
inline constexpr int kWaistYawMotor = 12;
inline constexpr int kWaistRollMotor = 13;
inline constexpr int kWaistPitchMotor = 14;

/// Pose of the site "imu_pelvis" in the pelvis frame (fixed: a translation, axes aligned).
Eigen::Isometry3d g1_imu_in_pelvis();

/// Pose of the site "lidar" (the point cloud's frame, `frame_id` "lidar") in the pelvis frame for
/// the given waist angles in radians: Rz(yaw) * T(waist_roll_link) * Rx(roll) * Ry(pitch) * T(site).
Eigen::Isometry3d g1_lidar_in_pelvis(double waist_yaw_rad, double waist_roll_rad, double waist_pitch_rad);

/// The same at the default pose (waist joints at zero): the fixed extrinsic, when the waist is
/// not measured.
Eigen::Isometry3d g1_lidar_in_pelvis_default();

}  // namespace scenebot::odometry
