#pragma once
// Can a body follow this reference? (`scenebot check`). Per frame:
//
//   - balance: the zero-moment point of the reference's centre of mass (its ground projection
//     moved by the acceleration, c_xy - (c_z - z) / (g + c''_z) * c''_xy, no angular momentum)
//     against the support polygon: the soles of feet resting on the floor or terrain, the seat
//     under a pelvis labelled on terrain, hands labelled on terrain, knees resting on a surface. A stretch longer than
//     `max_outside_s` with the point outside by more than `margin_m`, or with nothing holding the
//     body up for longer than `max_flight_s`, cannot be followed by any controller;
//   - labels: each label that is on names a link and a surface (terrain: the floor and the boxes;
//     object: the object's box at that frame); a link farther than `reach_m` from it for longer
//     than `max_outside_s` cannot make the contact.
//
// The static centre of mass against the same polygon is reported beside it (a slow motion such
// as sitting down has the two equal).

#include <mujoco/mujoco.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/control/contact_labels.hpp"
#include "scenebot/motion/motion.hpp"
#include "scenebot/scene/scene.hpp"

namespace scenebot::scene {

struct CheckConfig {
  double support_height_m = 0.05;  ///< a sole this close above the surface under it rests on it ...
  double support_speed_m_s = 2.0;  ///< ... while its centre moves slower than this (a foot slides or pivots under load)
  double knee_support_height_m = 0.08;  ///< a knee joint this close above a surface rests on it (kneeling)
  double margin_m = 0.05;               ///< the zero-moment point may leave the polygon by this (retarget noise)
  double max_outside_s = 0.4;  ///< longer stretches outside the polygon (or out of reach) are infeasible: longer than a
                               ///< step takes to catch the body
  double max_flight_s = 0.6;   ///< longer stretches with no support are infeasible
  double reach_m = 0.05;       ///< a labelled link farther than this from its surface cannot touch it
  double accel_span_s = 0.04;  ///< the centre of mass's acceleration: central differences over +-this
  double seat_back_m = 0.08;   ///< the seat a pelvis rests on, in its heading frame around the seat
  double seat_front_m = 0.12;  ///< point: this far back and forward (the thighs) ...
  double seat_half_width_m = 0.12;  ///< ... and to either side
  /// check_collisions: a robot geom deeper than this in the terrain collides, more than a tracker
  /// absorbs (the simulation pushes a shallower one out: every seated reference is 4-5 cm into its
  /// seat, the seat point being 10 cm under the pelvis origin where the G1's pelvis reaches 15 cm;
  /// a foot planted 1-3 cm under its plateau's top, the median of its contacts) ...
  double collision_depth_m = 0.05;
  double contact_sink_m = 0.06;   ///< ... and a link labelled on the terrain deeper than this
  double max_collision_s = 0.04;  ///< ... and a longer stretch of it is infeasible (more than two frames)
};

/// What a scene offers to stand, sit and lean on, besides the floor at z = 0.
struct SceneGeometry {
  std::vector<TerrainBox> terrain;    ///< static boxes
  std::optional<ObjectModel> object;  ///< its size and its pose at every frame
};

/// The boxes and object of a reconstruction.
SceneGeometry scene_geometry(const Reconstruction& r);

/// The boxes and object of a MuJoCo scene: the world body's axis-aligned box geoms (terrain), and
/// a body named "object" with a box geom whose trajectory is object_trajectory.csv beside the file.
/// Throws std::runtime_error naming the file when it does not load.
SceneGeometry read_scene_geometry(const std::string& scene_xml);

struct FrameCheck {
  double zmp_outside_m = 0;   ///< signed distance to the support polygon: > 0 outside, < 0 inside; NaN: flight (nothing
                              ///< touches, or the centre of mass falls at over 3/4 g)
  double com_outside_m = 0;   ///< the same for the centre of mass straight down
  std::uint8_t supports = 0;  ///< bit per link (contact::Link) that holds the body up
  std::uint16_t unreachable = 0;  ///< bit per label that is on and out of reach
  float penetration_m = 0;  ///< check_collisions: how deep the robot geom farthest beyond what it may is in the terrain
  std::int16_t colliding_body = -1;  ///< its body in the scene's model (-1: none beyond)
};

/// Frames [begin, end) that no controller can follow, and why.
struct Span {
  int begin = 0, end = 0;
  std::string why;
};

struct ReferenceCheck {
  double fps = 50;
  std::vector<FrameCheck> frames;
  std::vector<Span> infeasible;
  int frames_outside = 0;      ///< zero-moment point outside by more than the margin
  int frames_flight = 0;       ///< nothing holds the body up
  int frames_unreachable = 0;  ///< some label out of reach
  int frames_colliding = 0;    ///< check_collisions: a robot geom in the terrain
  double worst_outside_m = 0;  ///< the farthest the zero-moment point gets outside (< 0: it stays inside)
  int worst_frame = -1;
  bool feasible() const { return infeasible.empty(); }
  /// One line: "feasible: ..." or "INFEASIBLE: <spans with times>".
  std::string summary() const;
};

/// Checks `motion` on our G1 (`g1` = g1.xml) with its labels (one per frame, or none: free space)
/// in `scene`. Throws std::invalid_argument where the labels do not match the motion's frames.
ReferenceCheck check_reference(const mjModel* g1, const motion::RobotMotion& motion,
                               const std::vector<control::contact::Labels>& labels, const SceneGeometry& scene,
                               const CheckConfig& config = {});

/// Adds to `check` (of the same motion and labels) whether the reference's pose goes through the
/// terrain: per frame, MuJoCo's own collision of every robot geom with the terrain (the world
/// body's geoms of `scene`, a scene.xml holding our G1: the swing foot through a box edge, a knee
/// through a box side), beyond CheckConfig::collision_depth_m (contact_sink_m for a link whose
/// label puts it on the terrain); a stretch of it longer than max_collision_s is infeasible
/// ("collision: 13.04-14.02 s with left_ankle_roll_link up to 5.9 cm into the terrain (at 13.32 s)").
void check_collisions(const mjModel* scene, const motion::RobotMotion& motion,
                      const std::vector<control::contact::Labels>& labels, ReferenceCheck& check,
                      const CheckConfig& config = {});

/// The two distances over time, the margin, and the infeasible stretches, as a PNG.
void write_check_plot(const ReferenceCheck& check, const std::string& title, const std::string& png_path);

}  // namespace scenebot::scene
