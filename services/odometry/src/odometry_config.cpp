#include "scenebot/odometry/odometry_config.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

#include "scenebot/core/config.hpp"

namespace scenebot::odometry {
namespace {

using config::ConfigError;

std::string where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

template <class T>
T scalar(const YAML::Node& node, const std::string& path, const std::string& field) {
  if (!node.IsScalar()) throw ConfigError(where(path, node) + ": field '" + field + "': expected a scalar");
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    const char* what = std::is_same_v<T, bool> ? "true or false" : std::is_same_v<T, std::string> ? "a string" : "a number";
    throw ConfigError(where(path, node) + ": field '" + field + "': expected " + what);
  }
}

}  // namespace

OdometryServiceConfig odometry_config_from_yaml(const YAML::Node& node, const std::string& path,
                                                OdometryServiceConfig c) {
  if (!node || node.IsNull()) return c;
  if (!node.IsMap()) throw ConfigError(where(path, node) + ": field 'odometry': expected a mapping");
  LioConfig& l = c.lio;
  using Setter = std::function<void(const YAML::Node&, const std::string&)>;
  const auto num = [&](double& v) -> Setter {
    return [&v, &path](const YAML::Node& n, const std::string& f) { v = scalar<double>(n, path, f); };
  };
  const auto integer = [&](int& v) -> Setter {
    return [&v, &path](const YAML::Node& n, const std::string& f) { v = scalar<int>(n, path, f); };
  };
  const std::map<std::string, Setter> fields{
      {"extrinsic",
       [&](const YAML::Node& n, const std::string& f) {
         const auto v = scalar<std::string>(n, path, f);
         if (v != "waist" && v != "fixed") throw std::invalid_argument("must be 'waist' or 'fixed'");
         c.waist_extrinsic = v == "waist";
       }},
      {"lidar_time_offset_s", num(c.lidar_time_offset_s)},
      {"publish_propagated_every", integer(c.publish_propagated_every)},
      {"gravity_m_s2", num(l.gravity_m_s2)},
      {"gyro_noise_rad_s_per_sqrt_hz", num(l.gyro_noise_rad_s_per_sqrt_hz)},
      {"accel_noise_m_s2_per_sqrt_hz", num(l.accel_noise_m_s2_per_sqrt_hz)},
      {"gyro_bias_walk_rad_s2_per_sqrt_hz", num(l.gyro_bias_walk_rad_s2_per_sqrt_hz)},
      {"accel_bias_walk_m_s3_per_sqrt_hz", num(l.accel_bias_walk_m_s3_per_sqrt_hz)},
      {"init_duration_s", num(l.init_duration_s)},
      {"init_max_gyro_rad_s", num(l.init_max_gyro_rad_s)},
      {"init_max_accel_std_m_s2", num(l.init_max_accel_std_m_s2)},
      {"init_require_still",
       [&](const YAML::Node& n, const std::string& f) { l.init_require_still = scalar<bool>(n, path, f); }},
      {"floor_fraction", num(l.floor_fraction)},
      {"level_floor", [&](const YAML::Node& n, const std::string& f) { l.level_floor = scalar<bool>(n, path, f); }},
      {"deskew", [&](const YAML::Node& n, const std::string& f) { l.deskew = scalar<bool>(n, path, f); }},
      {"min_range_m", num(l.min_range_m)},
      {"max_range_m", num(l.max_range_m)},
      {"scan_voxel_m", num(l.scan_voxel_m)},
      {"max_scan_points", integer(l.max_scan_points)},
      {"map_voxel_m", num(l.map.voxel_m)},
      {"map_max_points_per_voxel", integer(l.map.max_points_per_voxel)},
      {"map_min_point_spacing_m", num(l.map.min_point_spacing_m)},
      {"map_radius_m", num(l.map.radius_m)},
      {"map_search_voxels", integer(l.map.search_voxels)},
      {"max_iterations", integer(l.max_iterations)},
      {"neighbours", integer(l.neighbours)},
      {"max_neighbour_distance_m", num(l.max_neighbour_distance_m)},
      {"plane_max_residual_m", num(l.plane_max_residual_m)},
      {"point_sigma_m", num(l.point_sigma_m)},
      {"min_matches", integer(l.min_matches)},
      {"max_imu_gap_s", num(l.max_imu_gap_s)},
      {"clock_jump_s", num(l.clock_jump_s)},
      {"zero_velocity_sigma_m_s", num(l.zero_velocity_sigma_m_s)},
      {"still_max_gyro_rad_s", num(l.still_max_gyro_rad_s)},
      {"still_max_accel_dev_m_s2", num(l.still_max_accel_dev_m_s2)},
  };
  for (const auto& kv : node) {
    const auto key = config::yaml_key(kv.first, path, "odometry");
    const std::string field = "odometry." + key;
    const auto it = fields.find(key);
    if (it == fields.end()) throw ConfigError(where(path, kv.first) + ": unknown field '" + field + "'");
    try {
      it->second(kv.second, field);
      if (key == "publish_propagated_every" && c.publish_propagated_every < 1) throw std::invalid_argument("must be >= 1");
      if (key == "lidar_time_offset_s" && !std::isfinite(c.lidar_time_offset_s)) {
        throw std::invalid_argument("must be finite");
      }
    } catch (const std::invalid_argument& e) {
      throw ConfigError(where(path, kv.second) + ": field '" + field + "': " + e.what());
    }
  }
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
        throw ConfigError(where(path, node[key]) + ": field 'odometry." + key + "': " + what);
      }
    }
    throw ConfigError(where(path, node) + ": field 'odometry': " + what);
  }
  return c;
}

}  // namespace scenebot::odometry
