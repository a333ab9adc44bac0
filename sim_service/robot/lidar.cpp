// The Livox-like pattern: point k of the endless sequence (k = scan * points_per_scan + i) takes
// its azimuth and elevation from the R2 low-discrepancy sequence (Roberts 2018), elevation
// uniform in sin so the points are uniform over the sphere band. No two scans repeat.
#include "scenebot/sim/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace scenebot::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPlastic = 1.32471795724474602596;  // x^3 = x + 1
constexpr double kA1 = 1.0 / kPlastic;
constexpr double kA2 = 1.0 / (kPlastic * kPlastic);

double frac(double x) { return x - std::floor(x); }

}  // namespace

LivoxPattern::LivoxPattern(LivoxConfig config) : config_(config) {
  if (config_.points_per_scan <= 0 || config_.period_s <= 0 || config_.max_elevation_deg <= config_.min_elevation_deg)
    throw std::invalid_argument("LivoxPattern: bad config");
}

void LivoxPattern::directions(std::int64_t scan, std::vector<double>& dirs, std::vector<float>& offsets) const {
  const int n = config_.points_per_scan;
  dirs.resize(3 * static_cast<std::size_t>(n));
  offsets.resize(static_cast<std::size_t>(n));
  const double s0 = std::sin(config_.min_elevation_deg * kPi / 180);
  const double s1 = std::sin(config_.max_elevation_deg * kPi / 180);
  // The sequence index, reduced so the products stay exact enough in double.
  const std::int64_t base = (scan * n) % (std::int64_t{1} << 40);
  const double u0 = frac(0.5 + kA1 * static_cast<double>(base));
  const double v0 = frac(0.5 + kA2 * static_cast<double>(base));
  for (int i = 0; i < n; ++i) {
    const double u = frac(u0 + kA1 * i), v = frac(v0 + kA2 * i);
    const double az = 2 * kPi * u;
    const double sz = s0 + v * (s1 - s0);
    const double cz = std::sqrt(1 - sz * sz);
    double* d = &dirs[3 * static_cast<std::size_t>(i)];
    d[0] = cz * std::cos(az);
    d[1] = cz * std::sin(az);
    d[2] = sz;
    offsets[static_cast<std::size_t>(i)] = static_cast<float>(config_.period_s * i / n);
  }
}

std::vector<LidarPoint> LivoxPattern::scan(const RayCaster& caster, const double pos[3], const double mat[9],
                                           double t) const {
  const auto scan_no = static_cast<std::int64_t>(std::floor(t / config_.period_s + 1e-9));
  std::vector<double> dirs;
  std::vector<float> offsets;
  directions(scan_no, dirs, offsets);
  const int n = config_.points_per_scan;
  std::vector<double> world(dirs.size());
  for (int i = 0; i < n; ++i) {
    const double* d = &dirs[3 * static_cast<std::size_t>(i)];
    double* w = &world[3 * static_cast<std::size_t>(i)];
    for (int r = 0; r < 3; ++r) w[r] = mat[3 * r] * d[0] + mat[3 * r + 1] * d[1] + mat[3 * r + 2] * d[2];
  }
  std::vector<double> dist(static_cast<std::size_t>(n));
  std::vector<int> geom(static_cast<std::size_t>(n));
  caster.cast_batch_from(pos, world.data(), n, dist.data(), geom.data());
  std::vector<LidarPoint> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double r = dist[static_cast<std::size_t>(i)];  // unit directions: r is in metres
    if (r < 0 || r < config_.min_range_m || r > config_.max_range_m) continue;
    const double* d = &dirs[3 * static_cast<std::size_t>(i)];
    out.push_back(LidarPoint{static_cast<float>(d[0] * r), static_cast<float>(d[1] * r), static_cast<float>(d[2] * r),
                             static_cast<float>(1.0 / std::max(1.0, r)), offsets[static_cast<std::size_t>(i)],
                             geom[static_cast<std::size_t>(i)]});
  }
  return out;
}

}  // namespace scenebot::sim
