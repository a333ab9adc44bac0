#pragma once
// The stages of the hindsight reconstruction over one shared context (reconstruct.cpp runs them in
// this order; tracks.cpp is the first, shared with the reference check). Private to trainer/scene
// and its tests.
//   contact_edges.cpp  terrain edges: a link at rest in the world (feet and seat, later hands)
//   plateaus.cpp       a square plateau per terrain edge, similar neighbours merged
//   grasp.cpp          the carried object: both hands hold their distance while the pair travels
//   carving.cpp        links not touching a plateau must not be inside it: cut, split, or prune
//   labels.cpp         the per-frame contact labels and the elevation map

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <utility>
#include <vector>

#include "scenebot/motion/motion.hpp"
#include "scenebot/scene/scene.hpp"
#include "tracks.hpp"

namespace scenebot::scene::stages {

/// What every stage reads (the motion's tracks and their derivatives) and the reconstruction the
/// stages build in turn.
struct Context {
  /// Tracks the motion (at least 2 frames, validated) and derives what the stages share; the
  /// motion and the config are referred to, not copied: both outlive the context.
  Context(const mjModel* model, const motion::RobotMotion& motion, const SceneConfig& config);
  Context(const mjModel*, motion::RobotMotion&&, const SceneConfig&) = delete;
  Context(const mjModel*, const motion::RobotMotion&, SceneConfig&&) = delete;

  const mjModel* m;
  const motion::RobotMotion& motion;
  const SceneConfig& c;
  int n;           ///< frames
  std::size_t nn;  ///< frames, as an index
  double fps;
  int min_frames;  ///< the shortest contact, min_contact_s
  Tracks t;
  std::array<std::vector<Eigen::Vector3d>, kNumLinks> p;  ///< each key link's point per frame
  std::array<std::vector<double>, kNumLinks> speed, accel;
  std::vector<double> sole_z;         ///< the lower sole's height per frame
  std::vector<double> com_off_soles;  ///< the centre of mass off the soles' polygon (> 0: outside; a seat holds it up)
  double palm;                        ///< the hand's collision radius
  Reconstruction r;

  /// A hand within the object's grasp at frame `f`.
  bool in_grasp(int link, int f) const;
  /// The plateau whose top a hand point is on (footprint + 5 cm, from approach_depth below the
  /// top to a palm and ground_height above it), or -1.
  int plateau_under_hand(const Eigen::Vector3d& q) const;
  /// The side of the square plateau a contact of this link builds (seat, foot or hand patch).
  double patch(const Edge& e) const;
};

inline bool is_hand(int link) { return link == kLeftWrist || link == kRightWrist; }

/// Terrain edges of one link: at rest in the world (and supported: a foot at its lowest nearby,
/// the pelvis sitting, a hand on a plateau or holding the body up), off the floor.
void add_terrain_edges(Context& x, int link);
/// A square plateau per live feet and seat edge, similar neighbours merged, top the median.
void build_plateaus(Context& x);
/// The carried object, if the hands held one (its two edges, pruned with the reason when not).
void find_object(Context& x);
/// Links not touching a plateau must not be inside it: the plateau is cut or split before a
/// contact is dropped; then boxes without contacts go, hands find their plateau, and contacts take
/// the frames a link spends below the top while landing or leaving.
void carve(Context& x);
/// One label row per frame from the live edges.
void write_labels(Context& x);
/// The elevation map of the boxes, over every link's reach and half a metre more.
void build_elevation(Context& x);

// Intervals where a predicate holds with hysteresis: enters on `enter`, stays while `stay`.
template <class Enter, class Stay>
std::vector<std::pair<int, int>> intervals(int n, int min_frames, Enter enter, Stay stay) {
  std::vector<std::pair<int, int>> out;
  int f = 0;
  while (f < n) {
    if (!enter(f)) {
      ++f;
      continue;
    }
    int e = f + 1;
    while (e < n && stay(e)) ++e;
    if (e - f >= min_frames) out.emplace_back(f, e);
    f = e;
  }
  return out;
}

inline Eigen::Vector3d mean_point(const std::vector<Eigen::Vector3d>& p, int b, int e) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (int f = b; f < e; ++f) s += p[static_cast<std::size_t>(f)];
  return s / std::max(1, e - b);
}

inline bool inside_xy(const TerrainBox& box, const Eigen::Vector2d& p, double margin = 0.0) {
  return p.x() > box.min.x() - margin && p.x() < box.max.x() + margin && p.y() > box.min.y() - margin &&
         p.y() < box.max.y() + margin;
}

}  // namespace scenebot::scene::stages
