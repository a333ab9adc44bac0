#pragma once
// A ray caster for the scene geometry with mj_ray's conventions and results (MuJoCo 2.2,
// geomgroup=NULL, flg_static=1): the same formulas per primitive, so the same hits and the same
// distances, but only the geoms a ray can reach are tested (a bounding-volume tree over the
// geoms' world boxes, nearest first, pruned by the best hit so far).
//
// Native: plane, sphere, capsule, ellipsoid, cylinder, box. Heightfields and meshes are culled
// by their world box, then handed to MuJoCo's own mj_rayHfield / mj_rayMesh (exact parity).
// Excluded as mj_ray does: invisible geoms (rgba alpha 0, or their material's alpha 0). Also
// excluded: every geom of the body subtree rooted at `exclude_body_tree_root` (e.g. the pelvis).

#include <mujoco/mujoco.h>

#include <vector>

namespace scenebot::sim {

class RayCaster {
 public:
  explicit RayCaster(const mjModel* model, int exclude_body_tree_root = -1);

  /// Refreshes the geoms' world poses from `data` (after mj_kinematics / mj_forward) and rebuilds
  /// the tree. `data` must outlive the casts that follow (heightfields and meshes read it).
  void update(const mjData* data);

  /// Nearest hit of the ray pnt + x*vec, x >= 0, as mj_ray: returns x (the distance in units of
  /// |vec|), or -1 with *geomid = -1 when nothing is hit. geomid may be null.
  double cast(const double pnt[3], const double vec[3], int* geomid) const;

  /// n rays: origins pnts[3i..3i+2], directions vecs[3i..3i+2]; dist[i] and geomid[i] (geomid
  /// may be null) as cast().
  void cast_batch(const double* pnts, const double* vecs, int n, double* dist, int* geomid) const;
  /// n rays from one origin.
  void cast_batch_from(const double pnt[3], const double* vecs, int n, double* dist,
                       int* geomid) const;

  /// Geom ids that can be hit (visible, outside the excluded subtree), ascending.
  const std::vector<int>& geoms() const { return ids_; }
  const mjModel* model() const { return m_; }

 private:
  struct Geom {
    int id;
    int type;
    double pos[3];
    double mat[9];
    double size[3];
  };
  struct Node {
    double lo[3], hi[3];
    int left;   // first child (the second is left + 1), or -1 for a leaf
    int first;  // leaf: first index into order_
    int count;  // leaf: number of geoms
  };

  double hit_geom(const Geom& g, const double pnt[3], const double vec[3]) const;
  void build(int index, int begin, int end);

  const mjModel* m_;
  const mjData* d_ = nullptr;
  std::vector<int> ids_;        // included geoms, ascending id
  std::vector<Geom> finite_;    // bounded geoms (the tree's leaves)
  std::vector<Geom> planes_;    // planes, tested against every ray
  std::vector<double> box_;     // world AABB of finite_[i]: lo xyz, hi xyz
  std::vector<int> order_;      // indices into finite_, in tree order
  std::vector<Node> nodes_;
  std::vector<Geom> leaf_;           // finite_ in tree order
  std::vector<float> soa_[6];        // their boxes in tree order, float: lo x, y, z, hi x, y, z
};

}  // namespace scenebot::sim
