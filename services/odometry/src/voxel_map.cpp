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
  const auto add = [&](int dx, int dy, int dz) {
    offsets_.push_back(static_cast<std::int64_t>(dx) + (static_cast<std::int64_t>(dy) << 21) +
                       (static_cast<std::int64_t>(dz) << 42));
    deltas_.push_back({dx, dy, dz});
  };
  add(0, 0, 0);
  if (config_.search_voxels == 7) {
    for (int a = 0; a < 3; ++a) {
      for (int s : {-1, 1}) add(a == 0 ? s : 0, a == 1 ? s : 0, a == 2 ? s : 0);
    }
  } else {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0 || dz != 0) add(dx, dy, dz);
  }
  block_size_ = static_cast<std::size_t>(config_.max_points_per_voxel);
  slots_.assign(std::size_t{1} << 15, Voxel{});
  mask_ = slots_.size() - 1;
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

std::size_t VoxelMap::probe(std::uint64_t key) const {
  std::size_t i = KeyHash{}(key) & mask_;
  while (slots_[i].key != key && slots_[i].key != kEmpty) i = (i + 1) & mask_;
  return i;
}

void VoxelMap::rehash(std::size_t capacity) {
  std::vector<Voxel> old(capacity, Voxel{});
  old.swap(slots_);
  mask_ = capacity - 1;
  for (const Voxel& v : old) {
    if (v.key != kEmpty) slots_[probe(v.key)] = v;
  }
}

bool VoxelMap::insert(const Eigen::Vector3f& p_w) {
  if (!p_w.allFinite()) return false;
  const std::uint64_t key = key_of(p_w);
  std::size_t slot = probe(key);
  if (slots_[slot].key == kEmpty) {
    // a new voxel: its block from the free list or the end of the pool; the table stays half empty
    if (2 * (num_voxels_ + 1) > slots_.size()) {
      rehash(2 * slots_.size());
      slot = probe(key);
    }
    Voxel& v = slots_[slot];
    v.key = key;
    v.count = 0;
    if (!free_blocks_.empty()) {
      v.block = free_blocks_.back();
      free_blocks_.pop_back();
    } else {
      v.block = static_cast<std::uint32_t>(pool_.size() / block_size_);
      pool_.resize(pool_.size() + block_size_);
    }
    ++num_voxels_;
  }
  Voxel& v = slots_[slot];
  if (v.count >= block_size_) return false;
  Eigen::Vector3f* pts = pool_.data() + v.block * block_size_;
  for (std::uint32_t j = 0; j < v.count; ++j) {
    if ((pts[j] - p_w).squaredNorm() < min_spacing2_) return false;
  }
  pts[v.count++] = p_w;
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
  // A neighbour voxel no nearer to the query than the current k-th best (or max_dist_m) can hold no
  // point that would be taken: it is skipped unread, which leaves the answer exactly as a full scan
  // gives it. Its distance is the query's to the shared face (edge, corner), from the same float
  // products key_of() uses, less a margin well above their rounding.
  float lo[3], hi[3];  // metres from the query to its voxel's lower and upper face, per axis
  bool prune = true;
  const auto voxel_m = static_cast<float>(config_.voxel_m);
  for (int a = 0; a < 3; ++a) {
    const float f = q_w[a] * inv_voxel_;
    const float i = std::floor(f);
    if (!(std::abs(i) < static_cast<float>(kLimit))) prune = false;  // clamped by key_of: no geometry
    const float margin = 1e-6f * (std::abs(f) + 1.0f);
    lo[a] = std::max(0.0f, f - i - margin) * voxel_m;
    hi[a] = std::max(0.0f, i + 1.0f - f - margin) * voxel_m;
  }
  for (std::size_t o = 0; o < offsets_.size(); ++o) {
    if (prune && o > 0) {
      float gap2 = 0;
      for (int a = 0; a < 3; ++a) {
        const int d = deltas_[o][static_cast<std::size_t>(a)];
        const float g = d < 0 ? lo[a] : d > 0 ? hi[a] : 0.0f;
        gap2 += g * g;
      }
      if (gap2 * (1.0f - 1e-5f) >= (n < k ? max_d2 : dist2[k - 1])) continue;
    }
    const Voxel& v = slots_[probe(centre + static_cast<std::uint64_t>(offsets_[o]))];
    if (v.key == kEmpty) continue;
    const Eigen::Vector3f* pts = pool_.data() + v.block * block_size_;
    for (std::uint32_t j = 0; j < v.count; ++j) {
      const Eigen::Vector3f& p = pts[j];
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
  for (Voxel& v : slots_) {
    if (v.key == kEmpty) continue;
    const std::uint64_t key = v.key;
    const auto coord = [&](int field) {
      const auto i = static_cast<std::int64_t>((key >> (21 * field)) & ((std::uint64_t{1} << 21) - 1)) - kBias;
      return (static_cast<double>(i) + 0.5) * config_.voxel_m;
    };
    const Eigen::Vector3d c(coord(0), coord(1), coord(2));
    if ((c - centre_w).squaredNorm() > r2) {
      num_points_ -= v.count;
      free_blocks_.push_back(v.block);
      v = Voxel{};
      ++removed;
    }
  }
  // linear probing has no tombstones: the survivors are re-inserted
  if (removed > 0) {
    num_voxels_ -= removed;
    rehash(slots_.size());
  }
  return removed;
}

std::vector<Eigen::Vector3f> VoxelMap::points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(num_points_);
  for (const Voxel& v : slots_) {
    if (v.key == kEmpty) continue;
    const Eigen::Vector3f* pts = pool_.data() + v.block * block_size_;
    out.insert(out.end(), pts, pts + v.count);
  }
  return out;
}

void VoxelMap::clear() {
  std::fill(slots_.begin(), slots_.end(), Voxel{});
  pool_.clear();
  free_blocks_.clear();
  num_voxels_ = 0;
  num_points_ = 0;
}

}  // namespace scenebot::odometry
