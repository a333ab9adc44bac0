#pragma once
// The odometry's local map: world points in a hash of cubic voxels (iVox-style, as Faster-LIO), each
// voxel holding a bounded number of points kept a minimum distance apart. Nearest neighbours are
// searched in the query's voxel and its neighbours, so a search costs the same whatever the map's
// size; the map stays bounded by trimming voxels beyond a radius around the robot.
//
// Storage, for the search's sake (7 voxel lookups per query, ~80k per scan): an open-addressing table
// of voxel records (key, point count, block) with linear probing, and one pool in which every voxel
// owns a block of max_points_per_voxel points. A lookup is one hashed probe into a flat array and the
// points are one contiguous run; std::unordered_map<key, std::vector> cost a bucket walk and two
// pointer hops per lookup (half of a scan's time went there).
//
// Copyable and movable (a plain value).

#include <Eigen/Core>

#include <array>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace scenebot::odometry {

struct VoxelMapConfig {
  double voxel_m = 0.5;              ///< voxel edge
  int max_points_per_voxel = 20;     ///< a full voxel takes no more points
  double min_point_spacing_m = 0.1;  ///< a point this close to one already in its voxel is not added
  double radius_m = 60.0;            ///< trim() drops voxels whose centre is farther from the robot
  int search_voxels = 7;             ///< 7: the voxel and its 6 face neighbours; 27: the full 3x3x3 block
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

class VoxelMap final {
 public:
  /// Throws std::invalid_argument for a bad config (see VoxelMapConfig::validate).
  explicit VoxelMap(VoxelMapConfig config);

  /// Adds a world point unless its voxel is full or holds a point within min_point_spacing_m.
  /// Returns whether it was added.
  bool insert(const Eigen::Vector3f& p_w);

  /// The up to `k` (<= kMaxK) nearest map points to `q_w` within `max_dist_m`, nearest first, among
  /// the searched voxels. Writes them to `out` and their squared distances to `dist2`; returns how many.
  static constexpr int kMaxK = 8;
  int nearest(const Eigen::Vector3f& q_w, int k, float max_dist_m, Eigen::Vector3f* out, float* dist2) const;

  /// Drops every voxel whose centre is farther than radius_m from `centre_w`; returns how many.
  std::size_t trim(const Eigen::Vector3d& centre_w);

  /// Every map point (a copy; for tools and benchmarks, not for the loop).
  std::vector<Eigen::Vector3f> points() const;

  std::size_t num_points() const { return num_points_; }
  std::size_t num_voxels() const { return num_voxels_; }
  const VoxelMapConfig& config() const { return config_; }
  void clear();

 private:
  struct KeyHash {
    std::size_t operator()(std::uint64_t k) const {
      // splitmix64 finaliser: neighbouring voxels land in unrelated buckets
      k ^= k >> 30;
      k *= 0xbf58476d1ce4e5b9ull;
      k ^= k >> 27;
      k *= 0x94d049bb133111ebull;
      k ^= k >> 31;
      return static_cast<std::size_t>(k);
    }
  };
  std::uint64_t key_of(const Eigen::Vector3f& p) const;
  static std::uint64_t pack(std::int64_t ix, std::int64_t iy, std::int64_t iz);

  // packed keys use 63 bits: this one is never a voxel's
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  struct Voxel {
    std::uint64_t key = kEmpty;
    std::uint32_t count = 0;  // points in its block
    std::uint32_t block = 0;  // its points: pool_[block * max_points_per_voxel ...]
  };
  /// The slot holding `key`, or the empty slot where it would go.
  std::size_t probe(std::uint64_t key) const;
  /// Re-inserts every live voxel into a table of `capacity` slots (a power of two).
  void rehash(std::size_t capacity);

  VoxelMapConfig config_;
  float inv_voxel_;
  float min_spacing2_;
  std::size_t block_size_;             // = max_points_per_voxel
  std::vector<std::int64_t> offsets_;  // packed-key deltas of the searched voxels
  std::vector<std::array<int, 3>> deltas_;  // the same as voxel index steps (dx, dy, dz)
  std::vector<Voxel> slots_;           // power-of-two size, at most half full
  std::size_t mask_ = 0;               // slots_.size() - 1
  std::vector<Eigen::Vector3f> pool_;  // block_size_ points per block
  std::vector<std::uint32_t> free_blocks_;  // blocks of trimmed voxels, reused first
  std::size_t num_voxels_ = 0;
  std::size_t num_points_ = 0;
};

}  // namespace scenebot::odometry
