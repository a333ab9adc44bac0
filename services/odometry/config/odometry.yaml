# scenebot-odometry: every key of the `odometry:` section with its default (docs/ODOMETRY.md).
# Units are in the names; all keys are optional; an unknown key is an error naming its line.
transport:
  vendor: cyclonedds
  domain_id: 0
odometry:
  # wire
  extrinsic: waist                  # waist: LiDAR pose from LowState's waist angles; fixed: the default pose's
  lidar_time_offset_s: 0.0          # added to scan stamps to put them on the LowState tick's clock
  publish_propagated_every: 1       # an IMU-propagated Odometry_ after every n-th LowState
  # IMU (continuous-time noise densities)
  gravity_m_s2: 9.81
  gyro_noise_rad_s_per_sqrt_hz: 5.0e-4
  accel_noise_m_s2_per_sqrt_hz: 3.0e-3
  gyro_bias_walk_rad_s2_per_sqrt_hz: 1.0e-5
  accel_bias_walk_m_s3_per_sqrt_hz: 1.0e-4
  # start: the robot stands still while the IMU is averaged; the floor must be in the first scan
  init_duration_s: 0.5
  init_max_gyro_rad_s: 0.05
  init_max_accel_std_m_s2: 0.3
  init_require_still: true          # scans are skipped until the IMU window is still
  floor_fraction: 0.05              # the lowest 5 % of the gravity-aligned first scan are the floor
  level_floor: true                 # roll and pitch at start from the floor's plane (not only the accelerometer)
  # scan
  deskew: true                      # false for a LiDAR that holds its pose per scan (scenebot-sim today)
  min_range_m: 0.5
  max_range_m: 60.0
  scan_voxel_m: 0.2
  max_scan_points: 6000
  # local map
  map_voxel_m: 0.5
  map_max_points_per_voxel: 20
  map_min_point_spacing_m: 0.1
  map_radius_m: 60.0
  map_search_voxels: 7              # 7: voxel + 6 face neighbours; 27: the full 3x3x3 block
  # registration
  max_iterations: 5
  neighbours: 5
  max_neighbour_distance_m: 1.0
  plane_max_residual_m: 0.1
  point_sigma_m: 0.03
  min_matches: 30
  # zero-velocity update while the IMU is still through a scan
  zero_velocity_sigma_m_s: 0.02     # 0: off
  still_max_gyro_rad_s: 0.05
  still_max_accel_dev_m_s2: 0.3
  max_imu_gap_s: 0.1
  clock_jump_s: 1.0                 # the LowState clock jumped this far either way: start over
