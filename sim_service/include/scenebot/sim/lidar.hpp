#pragma once
// A head LiDAR with a Livox MID-360-like pattern: 360 deg horizontal, -7..+52 deg vertical,
// about 20,000 points per 0.1 s scan, non-repetitive (each scan continues a low-discrepancy
// sequence, so consecutive scans fill the gaps of the previous ones), per-point time offsets.
// The G1's sensor site is "lidar" (common/assets/g1.xml).

#include <cstdint>
#include <vector>

#include "scenebot/sim/ray_caster.hpp"

namespace scenebot::sim {

struct LidarPoint {
  float x, y, z;        ///< metres, sensor frame
  float intensity;      ///< 0..1: 1 / max(1, range in m)
  float offset_time_s;  ///< time of the point after the scan's start, in [0, period)
  int geom;             ///< the geom hit
};

struct LivoxConfig {
  int points_per_scan = 20000;
  double period_s = 0.1;
  double min_elevation_deg = -7.0;
  double max_elevation_deg = 52.0;
  double min_range_m = 0.1;
  double max_range_m = 40.0;
};

class LivoxPattern {
 public:
  explicit LivoxPattern(LivoxConfig config = {});

  const LivoxConfig& config() const { return config_; }

  /// Unit directions (sensor frame, xyz per point) and time offsets of scan number `scan`.
  void directions(std::int64_t scan, std::vector<double>& dirs, std::vector<float>& offsets) const;

  /// One scan at time t (scan number floor(t / period)): the sensor at `pos` with rotation `mat`
  /// (row-major sensor-to-world, e.g. site_xmat). Misses and ranges outside
  /// [min_range_m, max_range_m] are dropped. The pose is held for the whole scan.
  std::vector<LidarPoint> scan(const RayCaster& caster, const double pos[3], const double mat[9],
                               double t) const;

 private:
  LivoxConfig config_;
};

}  // namespace scenebot::sim
