#include "scenebot/odometry/odometry_config.hpp"

#include <stdexcept>
#include <string>

#include "scenebot/core/yaml_fields.hpp"

namespace scenebot::odometry {

using config::ConfigError;

OdometryServiceConfig odometry_config_from_yaml(const YAML::Node& node, const std::string& path,
                                                OdometryServiceConfig c) {
  if (!node || node.IsNull()) return c;
  config::Fields f(node, path, "odometry");
  LioConfig& l = c.lio;
  std::string extrinsic = c.waist_extrinsic ? "waist" : "fixed";
  f.get<std::string>(
       "extrinsic", extrinsic, [](const std::string& v) { return v == "waist" || v == "fixed"; },
       "must be 'waist' or 'fixed'")
      .get("lidar_time_offset_s", c.lidar_time_offset_s)
      .get<int>("publish_propagated_every", c.publish_propagated_every, config::positive_int, "must be >= 1")
      .get("gravity_m_s2", l.gravity_m_s2)
      .get("gyro_noise_rad_s_per_sqrt_hz", l.gyro_noise_rad_s_per_sqrt_hz)
      .get("accel_noise_m_s2_per_sqrt_hz", l.accel_noise_m_s2_per_sqrt_hz)
      .get("gyro_bias_walk_rad_s2_per_sqrt_hz", l.gyro_bias_walk_rad_s2_per_sqrt_hz)
      .get("accel_bias_walk_m_s3_per_sqrt_hz", l.accel_bias_walk_m_s3_per_sqrt_hz)
      .get("init_duration_s", l.init_duration_s)
      .get("init_max_gyro_rad_s", l.init_max_gyro_rad_s)
      .get("init_max_accel_std_m_s2", l.init_max_accel_std_m_s2)
      .get("init_require_still", l.init_require_still)
      .get("floor_fraction", l.floor_fraction)
      .get("level_floor", l.level_floor)
      .get("deskew", l.deskew)
      .get("min_range_m", l.min_range_m)
      .get("max_range_m", l.max_range_m)
      .get("scan_voxel_m", l.scan_voxel_m)
      .get("max_scan_points", l.max_scan_points)
      .get("map_voxel_m", l.map.voxel_m)
      .get("map_max_points_per_voxel", l.map.max_points_per_voxel)
      .get("map_min_point_spacing_m", l.map.min_point_spacing_m)
      .get("map_radius_m", l.map.radius_m)
      .get("map_search_voxels", l.map.search_voxels)
      .get("max_iterations", l.max_iterations)
      .get("neighbours", l.neighbours)
      .get("max_neighbour_distance_m", l.max_neighbour_distance_m)
      .get("plane_max_residual_m", l.plane_max_residual_m)
      .get("point_sigma_m", l.point_sigma_m)
      .get("min_matches", l.min_matches)
      .get("max_imu_gap_s", l.max_imu_gap_s)
      .get("clock_jump_s", l.clock_jump_s)
      .get("zero_velocity_sigma_m_s", l.zero_velocity_sigma_m_s)
      .get("still_max_gyro_rad_s", l.still_max_gyro_rad_s)
      .get("still_max_accel_dev_m_s2", l.still_max_accel_dev_m_s2)
      .finish();
  c.waist_extrinsic = extrinsic == "waist";
  // the values together (ranges that depend on each other): the error points at the field's line
  try {
    l.validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const auto a = what.find("field '");
    const auto b = a == std::string::npos ? a : what.find('\'', a + 7);
    const std::string name = b == std::string::npos ? "" : what.substr(a + 7, b - a - 7);
    for (const std::string& key : {name, "map_" + name}) {
      if (!key.empty() && node[key]) {
        throw ConfigError(f.where(node[key]) + ": field 'odometry." + key + "': " + what);
      }
    }
    throw ConfigError(f.where(node) + ": field 'odometry': " + what);
  }
  return c;
}

}  // namespace scenebot::odometry
