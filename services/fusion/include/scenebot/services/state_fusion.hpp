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
};

class StateFusion final {
 public:
  explicit StateFusion(FusionOptions options = {});
  ~StateFusion();
  StateFusion(StateFusion&&) noexcept;
  StateFusion& operator=(StateFusion&&) noexcept;

  /// A pelvis IMU sample (quaternion, body gyro, body specific force) at `stamp_ns`.
  void add_imu(std::uint64_t stamp_ns, const msg::ImuSample& imu);
  /// A scan-registered odometry pose (Odometry_ with imu_propagated false; others are ignored).
  void add_odometry(const msg::Odometry& odometry);
  /// The root state after the newest IMU sample; empty before the first odometry pose.
  std::optional<msg::RootState> state() const;
  double yaw_bias() const;
  double yaw_sigma() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenebot::services
