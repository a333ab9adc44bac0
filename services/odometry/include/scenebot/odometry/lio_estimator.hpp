#pragma once
// LiDAR-inertial odometry of the G1's pelvis, FAST-LIO2 style (docs/ODOMETRY.md):
//   1. IMU propagation of an error-state Kalman filter (rotation, position, velocity, gyro and
//      accelerometer biases) between scans;
//   2. per-point deskew: each point is moved to the IMU frame at the scan's end with the pose the
//      IMU propagation gives at that point's time (and the LiDAR's pose on the moving waist then);
//   3. scan-to-map registration: the scan, voxel-downsampled, is matched point-to-plane against a
//      voxel-hashed local map (plane through the 5 nearest map points) in an iterated Kalman update;
//   4. map update with the registered scan (bounded: points per voxel, a radius around the robot);
//   plus a zero-velocity update while the IMU is still (where the LiDAR cannot see the motion).
//
// Frames: world = gravity-aligned (z up), origin on the floor below the pelvis's start position,
// x axis = the start heading of the pelvis (its yaw is zero at start). The root height comes from
// the floor seen in the first scan (the lowest 5 % of its gravity-aligned points). The state is
// kept for the IMU and reported for the pelvis.
//
//   LioEstimator lio(LioConfig{});
//   lio.add_imu(sample);                     // every IMU sample, in time order
//   lio.add_scan(scan);                      // every scan (stamp = its start)
//   for (const PelvisState& s : lio.process()) ...   // scans now covered by IMU, registered
//   if (auto s = lio.latest()) ...           // the newest IMU-propagated state
//
// Not thread-safe (one owner feeds and reads it). Copyable and movable.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/odometry/g1_sensors.hpp"
#include "scenebot/odometry/voxel_map.hpp"

namespace scenebot::odometry {

/// One IMU sample with the LiDAR's pose at the same instant (it moves with the waist).
struct ImuSample {
  double t_s = 0;                                   ///< on the scans' clock
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();  ///< IMU frame
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();  ///< IMU frame, specific force (+g up at rest)
  /// Pose of the LiDAR in the pelvis frame at t_s (g1_lidar_in_pelvis of the waist angles).
  Eigen::Isometry3d lidar_in_pelvis = g1_lidar_in_pelvis_default();
};

/// One LiDAR point (PointCloud_'s LidarPoint_ without intensity).
struct ScanPoint {
  float x, y, z;        ///< metres, LiDAR frame
  float offset_time_s;  ///< after the scan's stamp
};

struct LidarScan {
  double stamp_s = 0;  ///< the scan's start, on the IMU's clock
  std::vector<ScanPoint> points;
};

struct LioConfig {
  // frames
  Eigen::Isometry3d imu_in_pelvis = g1_imu_in_pelvis();
  double gravity_m_s2 = 9.81;
  // IMU noise, continuous time (the sim's ImuNoise::typical() at 200 Hz is 2.5e-4 and 1.4e-3)
  double gyro_noise_rad_s_per_sqrt_hz = 5e-4;
  double accel_noise_m_s2_per_sqrt_hz = 3e-3;
  double gyro_bias_walk_rad_s2_per_sqrt_hz = 1e-5;
  double accel_bias_walk_m_s3_per_sqrt_hz = 1e-4;
  // start: the robot stands still while the IMU is averaged
  double init_duration_s = 0.5;          ///< IMU time averaged before the first scan is used
  double init_max_gyro_rad_s = 0.05;     ///< still below this mean |gyro|: the gyro bias is its mean
  double init_max_accel_std_m_s2 = 0.3;  ///< and below this spread of the accelerometer
  /// true: scans are skipped until the IMU window is still (a moving start corrupts the biases);
  /// false: start anyway, biases zero
  bool init_require_still = true;
  double floor_fraction = 0.05;          ///< the lowest points of the first scan taken as the floor
  bool level_floor = true;               ///< take roll and pitch at start from the floor's plane too
  // scan
  /// true: each point is moved with the pose at its own time (offset_time_s). false: every point is
  /// taken at the scan's stamp, for a LiDAR that holds its pose per scan (today's scenebot-sim).
  bool deskew = true;
  double min_range_m = 0.5;   ///< nearer points are dropped (the robot's own arms)
  double max_range_m = 60.0;
  double scan_voxel_m = 0.2;  ///< downsampling voxel (one point kept per voxel: nearest its centre)
  int max_scan_points = 6000;  ///< after downsampling, an even subset beyond this
  // local map
  VoxelMapConfig map{};
  // registration
  int max_iterations = 5;
  int neighbours = 5;                     ///< map points per plane fit
  double max_neighbour_distance_m = 1.0;  ///< the farthest of them from the point
  double plane_max_residual_m = 0.1;      ///< every neighbour this close to the fitted plane
  double point_sigma_m = 0.03;            ///< point-to-plane measurement deviation
  int min_matches = 30;                   ///< fewer: the scan is not registered (IMU only)
  // zero-velocity update: while the IMU is still through a scan, the velocity is taken as zero too
  // (a robot standing where the LiDAR sees only a floor, or nothing, does not drift on its IMU)
  double zero_velocity_sigma_m_s = 0.02;  ///< its deviation; 0: off
  double still_max_gyro_rad_s = 0.05;     ///< still: every sample's |gyro - bias| below this
  double still_max_accel_dev_m_s2 = 0.3;  ///< and ||accel - bias| - g| below this
  double max_imu_gap_s = 0.1;             ///< a longer gap between IMU samples is counted
  /// An IMU sample this far before or after the previous one is a jump of the robot's clock (the robot
  /// or the sim restarted, a re-sync, a glitch): the estimator starts over on the new clock instead of
  /// dropping every sample until the new clock passes the old one, or integrating across the gap.
  double clock_jump_s = 1.0;

  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// The pelvis's estimated state.
struct PelvisState {
  double t_s = 0;
  Eigen::Vector3d position_w = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat_w = Eigen::Quaterniond::Identity();  ///< pelvis to world
  Eigen::Vector3d lin_vel_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d ang_vel_b = Eigen::Vector3d::Zero();  ///< pelvis frame
  /// 6x6 over (x y z, rx ry rz): position in the world, rotation error in the pelvis frame.
  Eigen::Matrix<double, 6, 6> pose_cov = Eigen::Matrix<double, 6, 6>::Zero();
  /// 6x6 over (vx vy vz world, wx wy wz pelvis).
  Eigen::Matrix<double, 6, 6> twist_cov = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_m_s2 = Eigen::Vector3d::Zero();
  bool imu_propagated = false;  ///< false: the state right after a scan's update
};

/// What happened to the scans and samples so far.
struct LioCounters {
  std::uint64_t imu_samples = 0;
  std::uint64_t imu_out_of_order = 0;  ///< not newer than the previous sample: dropped
  std::uint64_t imu_gaps = 0;          ///< gaps longer than max_imu_gap_s
  std::uint64_t scans_received = 0;
  std::uint64_t scans_registered = 0;
  std::uint64_t scans_skipped = 0;      ///< before the start (IMU not averaged yet) or out of order
  std::uint64_t scans_unmatched = 0;    ///< fewer than min_matches planes: IMU only
  std::uint64_t zero_velocity_updates = 0;  ///< scans through which the IMU was still
  std::uint64_t floor_fit_failed = 0;   ///< the start used the accelerometer only
  std::uint64_t resets = 0;             ///< a non-finite state: started over
  std::uint64_t clock_jumps = 0;        ///< the IMU clock jumped by more than clock_jump_s: started over
  // the last registered scan
  int last_points = 0;       ///< after the range filter
  int last_downsampled = 0;  ///< used in the update
  int last_matched = 0;
  int last_iterations = 0;
  /// Where the last registered scan's time went (steady clock, ms), stage by stage in pipeline order.
  struct StageTimes {
    double downsample_ms = 0;       ///< range filter and one point per voxel
    double propagate_ms = 0;        ///< IMU propagation through the scan (the deskew's poses)
    double deskew_ms = 0;           ///< every kept point moved to the IMU frame at the scan's end
    double correspondences_ms = 0;  ///< nearest map points and plane fits, every search of the update
    double update_ms = 0;           ///< residuals, Jacobians and the iterated solve
    double map_ms = 0;              ///< map insert and trim
  } last_stage_ms;
};

class LioEstimator final {
 public:
  enum class Status { kInitializing, kTracking };

  /// Throws std::invalid_argument for a bad config.
  explicit LioEstimator(LioConfig config);

  /// Adds an IMU sample; a sample not newer than the previous one is dropped and counted. One more
  /// than clock_jump_s before or after the previous one starts the estimator over (queued scans and
  /// IMU samples dropped, counted in clock_jumps): a stationary start is needed again.
  void add_imu(const ImuSample& sample);
  /// Queues a scan; process() registers it once an IMU sample at or after its last point arrived.
  void add_scan(LidarScan scan);
  /// Registers every queued scan the IMU now covers, oldest first; returns their states.
  std::vector<PelvisState> process();

  /// The newest state: the last registered scan's, propagated through every later IMU sample.
  /// Empty before the first scan was registered.
  std::optional<PelvisState> latest() const;

  Status status() const { return status_; }
  const LioCounters& counters() const { return counters_; }
  const VoxelMap& map() const { return map_; }
  const LioConfig& config() const { return config_; }
  /// Root height the start took from the floor (m above it); 0 before.
  double start_height_m() const { return start_height_m_; }
  /// Drops the map and the state; the next scans start over (a stationary start is needed again).
  void reset();

  // Error-state layout: rotation (right perturbation), position, velocity, gyro bias, accel bias.
  static constexpr int kDim = 15;
  using Cov = Eigen::Matrix<double, kDim, kDim>;

 private:
  struct NavState {
    double t_s = 0;
    Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();  // IMU to world
    Eigen::Vector3d pos = Eigen::Vector3d::Zero();      // IMU in world
    Eigen::Vector3d vel = Eigen::Vector3d::Zero();
    Eigen::Vector3d bg = Eigen::Vector3d::Zero();
    Eigen::Vector3d ba = Eigen::Vector3d::Zero();
    Cov cov = Cov::Identity();
    std::size_t cursor = 0;  // index into imu_ of the last sample at or before t_s
  };
  struct PoseAt {
    double t_s;
    Eigen::Matrix3d rot;  // LiDAR to world
    Eigen::Vector3d pos;
  };

  void step(NavState& s, const ImuSample& a, const ImuSample& b, double dt, bool with_cov) const;
  void propagate_to(NavState& s, double t_s, std::vector<PoseAt>* trace, bool with_cov) const;
  Eigen::Isometry3d lidar_in_imu_at(const NavState& s, double t_s) const;
  bool initialize(const LidarScan& scan, double t_end);
  void register_scan(const LidarScan& scan, double t_end);
  void downsample(const LidarScan& scan);
  void deskew(const std::vector<PoseAt>& trace, const NavState& end);
  int update(NavState& s, bool still);
  bool imu_still(const NavState& from, double t_end) const;
  void insert_scan(const NavState& s);
  void refresh_head();
  void drop_old_imu();
  PelvisState pelvis_state(const NavState& s, bool propagated) const;
  bool finite(const NavState& s) const;

  LioConfig config_;
  Eigen::Isometry3d pelvis_in_imu_;
  Eigen::Vector3d gravity_w_;
  Status status_ = Status::kInitializing;
  std::deque<ImuSample> imu_;
  std::deque<LidarScan> scans_;
  std::deque<double> scan_ends_;  // time of each queued scan's last point
  NavState filter_;  // at the last registered scan's end
  NavState head_;    // filter_ propagated to the newest IMU sample
  VoxelMap map_;
  LioCounters counters_;
  double start_height_m_ = 0;
  Eigen::Vector3d last_trim_pos_ = Eigen::Vector3d::Zero();
  // per-scan scratch (kept to avoid reallocating every scan)
  std::vector<int> kept_;                 // indices of the downsampled points
  std::vector<std::uint64_t> keys_, keys_tmp_;
  std::vector<Eigen::Vector3d> body_;     // the kept points in the IMU frame at the scan's end
  std::vector<float> range_;              // their range from the LiDAR
  std::vector<double> point_t_;           // their time
  struct Plane {
    Eigen::Vector3d normal;
    double offset;  // normal . x + offset = 0
    bool valid;
  };
  std::vector<Plane> planes_;
};

/// "initializing" / "tracking".
const char* to_string(LioEstimator::Status status);

}  // namespace scenebot::odometry
