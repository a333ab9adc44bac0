#pragma once
// Hindsight scene reconstruction (the paper's Algorithm 1): from a G1 motion alone, infer when
// and where each key link touched something, and build the terrain and objects that make the
// motion possible.
//
//   motion -> key-link tracks -> interaction graph (edges: link x scene node x interval)
//          -> terrain (plateaus merged into static boxes, carved where other links pass)
//          -> object (plates at the hands, one rigid box following the grasp)
//          -> contact-label track (T x 10) + MuJoCo scene + graph JSON + pictures
//
// Ground contacts (flat floor at z = 0) are not edges: the labels mark interactions with
// reconstructed terrain and objects, so a walk on flat ground is free-space tracking (all zeros).

#include <mujoco/mujoco.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/motion/motion.hpp"

namespace scenebot::scene {

/// The five robot nodes and the two scene nodes are the contact-label table's
/// (control/contact_labels.hpp): label index = 2 * link + scene.
using control::contact::Link;
using control::contact::Scene;
using enum control::contact::Link;
using enum control::contact::Scene;
inline constexpr Link kPelvisLink = kPelvis;  ///< the pelvis as the reconstruction names it

/// contact::link_name() as a C string (its names are literals).
inline const char* link_name(int link) { return control::contact::link_name(static_cast<Link>(link)).data(); }

/// Thresholds, with units. Loaded from YAML (`scene:` section) where a file is given.
struct SceneConfig {
  double contact_speed_m_s = 0.12;  ///< a link is still below this (world frame, terrain)
  double release_speed_m_s = 0.25;  ///< ... and moving again above this (hysteresis)
  double contact_accel_m_s2 = 4.0;  ///< and its acceleration is below this when contact starts
  double min_contact_s = 0.12;      ///< shorter contacts are noise
  double ground_height_m = 0.05;    ///< contacts lower than this are the floor (not labelled)
  double support_window_s = 0.5;    ///< a foot contact must be at its lowest height within +-window
  double support_tolerance_m = 0.03;
  double seat_max_pelvis_over_feet_m = 0.45;    ///< seat point (10 cm under the pelvis) this close above the soles ...
  double seat_min_pelvis_behind_feet_m = 0.20;  ///< ... and this far from over the feet: sitting
  double seat_min_com_off_feet_m =
      0.03;  ///< ... or the centre of mass this far off the soles' polygon (the seat holds it up)
  double seat_min_height_m = 0.15;           ///< a seat lower than this is the floor (sitting or lying on the ground)
  double hand_support_body_travel_m = 0.05;  ///< a still hand is a support only if the pelvis moves this much meanwhile
  double foot_patch_m = 0.26;                ///< square plateau side under a foot contact
  double hand_patch_m = 0.16;
  double seat_patch_m = 0.40;
  double merge_height_m = 0.04;    ///< plateaus of similar height merge ...
  double merge_gap_m = 0.35;       ///< ... when their squares come this close
  double carve_margin_m = 0.01;    ///< clearance left for a non-contact link
  double limb_radius_m = 0.05;     ///< a knee, elbow or shin probe is this thick (the G1's shin capsule: 4.5 cm)
  double approach_s = 0.5;         ///< a link this close in time to its own contact is landing or leaving ...
  double approach_depth_m = 0.03;  ///< ... when it dips no deeper than this below the top
  double resolution_m = 0.05;      ///< elevation map cell
  // objects
  double grasp_min_s = 0.5;
  double grasp_separation_min_m = 0.18;
  double grasp_separation_max_m = 1.0;
  double grasp_separation_tolerance_m = 0.04;  ///< the hands keep their distance this well
  double grasp_min_travel_m = 0.10;            ///< the grasped thing must move (else it is terrain) ...
  double grasp_min_lift_m = 0.05;              ///< ... and be lifted
  double friction = 0.8;                       ///< for the force-closure check
  double object_mass_kg = 2.0;
  double object_depth_m = 0.35;      ///< the extent the hands cannot see
  double object_max_height_m = 1.0;  ///< the tallest carried object
  double object_min_aspect = 1.0;    ///< height >= this x width (hand separation); 0: grasped at mid-height
  /// The simulated object's sides this far inside each palm at the median grasp (ObjectModel::grip_m)
  double object_grip_m = 0.02;
};

/// Checks the rules between fields (release above contact speed, grasp separations ordered, every
/// size, duration and rate positive); throws std::invalid_argument naming the fields.
/// reconstruct() calls it before it runs.
void validate(const SceneConfig& config);

/// Reads the `scene:` mapping of a YAML file; unknown keys and bad values name file, line, field.
SceneConfig load_scene_config(const std::string& path);

struct Edge {
  int link = 0;
  int scene = kTerrain;
  int begin = 0, end = 0;               ///< frames [begin, end)
  int still_begin = 0, still_end = 0;   ///< the frames it was at rest; [begin, end) adds landing,
                                        ///< leaving, and a foot pivoting on its toes or heel
  Eigen::Vector3d position_w{0, 0, 0};  ///< mean contact point
  int support = -1;                     ///< index of the terrain box holding it, or -1
  bool pruned = false;
  std::string prune_reason;
};

/// A static box of terrain: footprint [min, max] in x and y, from the floor up to `top_m`.
struct TerrainBox {
  Eigen::Vector2d min{0, 0}, max{0, 0};
  double top_m = 0;
  bool seat = false;
  std::vector<int> edges;  ///< the contacts it supports
};

struct ObjectModel {
  Eigen::Vector3d size_m{0, 0, 0};  ///< full extents: x depth, y across the hands, z height
  double mass_kg = 0;
  int grasp_begin = 0, grasp_end = 0;  ///< frames the hands hold it
  std::vector<Eigen::Vector3d> pos_w;  ///< reference trajectory, every frame
  std::vector<Eigen::Quaterniond> quat_w;
  std::array<Eigen::Vector3d, 2> plate_normal_obj;  ///< the hand plates' normals in the object frame
  /// The simulated box's sides this far inside each palm (SceneConfig::object_grip_m): the exported
  /// geom is 2 grip_m wider across the hands than the estimate `size_m`, so a controller that tracks
  /// the hands squeezes it (a box exactly between the palms is touched, never held).
  double grip_m = 0;
};

/// A 2.5D height grid rasterized from the terrain boxes.
struct ElevationMap {
  double resolution_m = 0.05;
  Eigen::Vector2d origin{0, 0};  ///< world xy of cell (0, 0)'s corner
  int nx = 0, ny = 0;
  std::vector<float> height_m;          ///< row-major, y then x
  double at(double x, double y) const;  ///< 0 outside the grid
};

struct Reconstruction {
  double fps = 50;
  int frames = 0;
  std::vector<Edge> edges;  ///< every candidate, pruned ones flagged
  std::vector<TerrainBox> terrain;
  std::optional<ObjectModel> object;
  ElevationMap elevation;
  std::vector<control::contact::Labels> labels;  ///< per frame
  /// key-link points per frame (world), for pictures and checks
  std::vector<std::array<Eigen::Vector3d, kNumLinks>> link_points;
  double seconds = 0;  ///< wall time of reconstruct()
};

/// Runs the whole reconstruction on our G1 model (`model` = g1.xml). Throws std::invalid_argument
/// for an empty motion, NaN, or a model that is not the G1.
Reconstruction reconstruct(const mjModel* model, const motion::RobotMotion& motion, const SceneConfig& config = {});

/// Feasibility of replaying the motion kinematically in its scene.
struct Feasibility {
  double max_support_residual_m = 0;  ///< |sole height - terrain height| over labelled foot contacts
  double max_penetration_m = 0;       ///< deepest non-contact link point inside the terrain
  int checked_contacts = 0;
  int worst_frame = -1;  ///< where the deepest intrusion happens
  std::string worst_link;
};
Feasibility check_feasibility(const mjModel* model, const motion::RobotMotion& motion, const Reconstruction& scene);

/// Writes one folder: scene.xml (+ g1.xml) for MuJoCo, labels.csv (T x 10), graph.json,
/// object_trajectory.csv, motion.csv, and PNG pictures where rendering is available.
/// Returns the files written.
std::vector<std::string> export_scene(const Reconstruction& scene, const motion::RobotMotion& motion,
                                      const std::string& dir, const SceneConfig& config);

}  // namespace scenebot::scene
