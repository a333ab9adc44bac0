#pragma once
// Root-state fusion at the IMU's rate (DESIGN.md "State estimation"): pitch and roll from the
// pelvis IMU's orientation; yaw from a Kalman filter on [yaw, gyro yaw-rate bias] that integrates
// the gyro's world-frame yaw rate and corrects with the odometry's yaw; position and velocity
// from the odometry, propagated by the IMU's acceleration between scans. An odometry pose arrives
// late (it is stamped at its scan): the filter rewinds to its stamp and replays the IMU samples
// since. The odometry pose and its covariance are held as MRPT's CPose3DPDFGaussian.
// No DDS, no MRPT in this header.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>

#include "scenebot/msg/scenebot.hpp"

namespace scenebot::services {

struct FusionOptions {
  double gyro_noise_rad_s = 0.0035;      ///< yaw-rate noise density (process noise)
  double bias_walk_rad_s2 = 1e-4;        ///< yaw-rate bias random walk
  double default_yaw_sigma_rad = 0.01;   ///< odometry yaw sigma when its covariance is empty
  double history_s = 1.0;                ///< IMU samples kept for replay
  /// An IMU stamp this far before or after the newest one is a jump of the robot's clock (a restart,
  /// a re-sync, a glitch): the filter starts over on the new clock rather than freeze or extrapolate.
  double clock_jump_s = 0.5;
};

/// What add_imu() did with a sample.
enum class ImuVerdict {
  kAccepted,   ///< newer than the last: the state moved to its stamp
  kStale,      ///< not newer than the last (a duplicate or a reordered sample): dropped
  kClockJump,  ///< more than clock_jump_s from the last: the filter started over (no state until the next odometry pose)
};

class StateFusion final {
 public:
  explicit StateFusion(FusionOptions options = {});
  ~StateFusion();
  StateFusion(StateFusion&&) noexcept;
  StateFusion& operator=(StateFusion&&) noexcept;

  /// A pelvis IMU sample (quaternion, body gyro, body specific force) at `stamp_ns`.
  ImuVerdict add_imu(std::uint64_t stamp_ns, const msg::ImuSample& imu);
  /// A scan-registered odometry pose (Odometry_ with imu_propagated false; others are ignored). A pose
  /// stamped more than clock_jump_s after the newest IMU sample, or more than history_s + clock_jump_s
  /// before it, is on another clock (from before a jump): ignored and counted.
  void add_odometry(const msg::Odometry& odometry);
  /// The root state after the newest IMU sample; empty before the first odometry pose.
  std::optional<msg::RootState> state() const;
  double yaw_bias() const;
  double yaw_sigma() const;
  /// Clock jumps seen (each one a restart), and odometry poses ignored as from another clock.
  std::uint64_t clock_jumps() const;
  std::uint64_t foreign_odometry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenebot::services
