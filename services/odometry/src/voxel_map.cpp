#include "scenebot/odometry/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace scenebot::odometry {
namespace {

// voxel indices are packed in 21 bits each around this bias: +-2^20 voxels (+-524 km at 0.5 m)
constexpr std::int64_t kBias = std::int64_t{1} << 20;
constexpr std::int64_t kLimit = kBias - 2;  // leaves room for the +-1 neighbour offsets

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("VoxelMapConfig: field '" + field + "' " + why);
}

}  // namespace

void VoxelMapConfig::validate() const {
  if (!(voxel_m > 0.01 && voxel_m <= 10)) bad("voxel_m", "must be in (0.01, 10] m");
  if (max_points_per_voxel < 1 || max_points_per_voxel > 1000) bad("max_points_per_voxel", "must be in [1, 1000]");
  if (!(min_point_spacing_m >= 0 && min_point_spacing_m < voxel_m)) {
    bad("min_point_spacing_m", "must be in [0, voxel_m)");
  }
  if (!(radius_m > voxel_m && std::isfinite(radius_m))) bad("radius_m", "must be finite and larger than voxel_m");
  if (search_voxels != 7 && search_voxels != 27) bad("search_voxels", "must be 7 or 27");
}

VoxelMap::VoxelMap(VoxelMapConfig config)
    : config_(config),
      inv_voxel_(static_cast<float>(1.0 / config.voxel_m)),
      min_spacing2_(static_cast<float>(config.min_point_spacing_m * config.min_point_spacing_m)) {
  config_.validate();
  // the query's own voxel first: most neighbours are found there
  offsets_.push_back(0);
  const auto delta = [](int dx, int dy, int dz) {
    return static_cast<std::int64_t>(dx) + (static_cast<std::int64_t>(dy) << 21) + (static_cast<std::int64_t>(dz) << 42);
  };
  if (config_.search_voxels == 7) {
    for (int a = 0; a < 3; ++a) {
      for (int s : {-1, 1}) offsets_.push_back(delta(a == 0 ? s : 0, a == 1 ? s : 0, a == 2 ? s : 0));
    }
  } else {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0 || dz != 0) offsets_.push_back(delta(dx, dy, dz));
  }
  voxels_.reserve(1 << 14);
}

std::uint64_t VoxelMap::pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  return static_cast<std::uint64_t>(ix + kBias) | (static_cast<std::uint64_t>(iy + kBias) << 21) |
         (static_cast<std::uint64_t>(iz + kBias) << 42);
}

std::uint64_t VoxelMap::key_of(const Eigen::Vector3f& p) const {
  const auto index = [&](float v) {
    const auto i = static_cast<std::int64_t>(std::floor(v * inv_voxel_));
    return std::clamp<std::int64_t>(i, -kLimit, kLimit);
  };
  return pack(index(p.x()), index(p.y()), index(p.z()));
}

bool VoxelMap::insert(const Eigen::Vector3f& p_w) {
  if (!p_w.allFinite()) return false;
  auto& voxel = voxels_[key_of(p_w)];
  if (static_cast<int>(voxel.size()) >= config_.max_points_per_voxel) return false;
  for (const auto& q : voxel) {
    if ((q - p_w).squaredNorm() < min_spacing2_) return false;
  }
  if (voxel.empty()) voxel.reserve(static_cast<std::size_t>(config_.max_points_per_voxel));
  voxel.push_back(p_w);
  ++num_points_;
  return true;
}

int VoxelMap::nearest(const Eigen::Vector3f& q_w, int k, float max_dist_m, Eigen::Vector3f* out, float* dist2) const {
  k = std::clamp(k, 0, kMaxK);
  if (k == 0 || !q_w.allFinite()) return 0;
  // sorted insertion into the k best (k is tiny)
  int n = 0;
  const float max_d2 = max_dist_m * max_dist_m;
  const std::uint64_t centre = key_of(q_w);
  for (const std::int64_t off : offsets_) {
    const auto it = voxels_.find(centre + static_cast<std::uint64_t>(off));
    if (it == voxels_.end()) continue;
    for (const auto& p : it->second) {
      const float d2 = (p - q_w).squaredNorm();
      if (d2 >= (n < k ? max_d2 : dist2[k - 1])) continue;
      int i = n < k ? n++ : k - 1;
      while (i > 0 && dist2[i - 1] > d2) {
        dist2[i] = dist2[i - 1];
        out[i] = out[i - 1];
        --i;
      }
      dist2[i] = d2;
      out[i] = p;
    }
  }
  return n;
}

std::size_t VoxelMap::trim(const Eigen::Vector3d& centre_w) {
  std::size_t removed = 0;
  const double r2 = config_.radius_m * config_.radius_m;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    const std::uint64_t key = it->first;
    const auto coord = [&](int field) {
      const auto i = static_cast<std::int64_t>((key >> (21 * field)) & ((std::uint64_t{1} << 21) - 1)) - kBias;
      return (static_cast<double>(i) + 0.5) * config_.voxel_m;
    };
    const Eigen::Vector3d c(coord(0), coord(1), coord(2));
    if ((c - centre_w).squaredNorm() > r2) {
      num_points_ -= it->second.size();
      it = voxels_.erase(it);
      ++removed;
    } else {
      ++it;
    }
  }
  return removed;
}

std::vector<Eigen::Vector3f> VoxelMap::points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(num_points_);
  for (const auto& [key, pts] : voxels_) out.insert(out.end(), pts.begin(), pts.end());
  return out;
}

void VoxelMap::clear() {
  voxels_.clear();
  num_points_ = 0;
}

}  // namespace scenebot::odometry
