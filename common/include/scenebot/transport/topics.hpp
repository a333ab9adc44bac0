#pragma once
// Topic names (DESIGN.md's wire table). ROS 2 convention: "rt/" prefix, as Unitree's.

namespace scenebot::topics {
inline constexpr const char* kLowState = "rt/lowstate";
inline constexpr const char* kLowCmd = "rt/lowcmd";
inline constexpr const char* kSecondaryImu = "rt/secondary_imu";
inline constexpr const char* kJointState = "rt/scenebot/joint_state";
inline constexpr const char* kImu = "rt/scenebot/imu";
inline constexpr const char* kLidar = "rt/scenebot/lidar";
inline constexpr const char* kOdometry = "rt/scenebot/odometry";
inline constexpr const char* kRootState = "rt/scenebot/root_state";
inline constexpr const char* kReference = "rt/scenebot/reference";
inline constexpr const char* kContactCommand = "rt/scenebot/contact_command";
inline constexpr const char* kJointTargets = "rt/scenebot/joint_targets";
inline constexpr const char* kEStop = "rt/scenebot/estop";
/// Operator commands to robot_service, as EStop_ samples whose `reason` is "arm", "active" or "disarm"
/// (docs/ROBOT_SERVICE.md).
inline constexpr const char* kArm = "rt/scenebot/arm";
inline constexpr const char* kHealth = "rt/scenebot/health";
inline constexpr const char* kGroundTruth = "rt/scenebot/ground_truth";
inline constexpr const char* kRolloutWeights = "rt/scenebot/rollout/weights";
inline constexpr const char* kRolloutRequest = "rt/scenebot/rollout/request";
inline constexpr const char* kRolloutBatch = "rt/scenebot/rollout/batch";
}  // namespace scenebot::topics
