#pragma once
// The `odometry:` section of scenebot-odometry's YAML config (services/odometry/config/odometry.yaml lists
// every key with its default). Validated at load: errors name the file, line and field.

#include <string>

#include <yaml-cpp/yaml.h>

#include "scenebot/odometry/lio_estimator.hpp"

namespace scenebot::odometry {

struct OdometryServiceConfig {
  LioConfig lio{};
  /// true ("extrinsic: waist"): the LiDAR's pose from the waist angles of each LowState;
  /// false ("extrinsic: fixed"): the default pose's (g1_lidar_in_pelvis_default).
  bool waist_extrinsic = true;
  /// Added to every scan's stamp to put it on the LowState tick's clock (0 for scenebot-sim).
  double lidar_time_offset_s = 0.0;
  /// An IMU-propagated Odometry_ after every n-th LowState (1: every one).
  int publish_propagated_every = 1;
};

/// Reads `node` (the `odometry:` mapping; null: `base` unchanged) over `base`. Every key is optional;
/// an unknown key, a wrong type or a value out of range throws config::ConfigError
/// ("FILE:LINE: field 'odometry.x': why").
OdometryServiceConfig odometry_config_from_yaml(const YAML::Node& node, const std::string& path,
                                                OdometryServiceConfig base = {});

}  // namespace scenebot::odometry
