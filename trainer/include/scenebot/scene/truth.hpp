#pragma once
// A reconstruction against the true scene of a capture: the boxes of a holosoma multi_boxes.obj
// (tops, footprints) and an object's true trajectory. Used by `scenebot reconstruct --truth` and
// the tests.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/motion/motion.hpp"
#include "scenebot/scene/scene.hpp"

namespace scenebot::scene {

/// One true box: its footprint (convex, counter-clockwise, world xy, m) and its top (m).
struct TrueBox {
  std::vector<Eigen::Vector2d> footprint;
  double top_m = 0;
};

/// Reads the boxes of an OBJ file of 8-vertex boxes (holosoma's multi_boxes.obj), every vertex
/// scaled by `scale` (the retarget's human -> robot scale) about the origin raised to `floor_m`
/// (the floor the capture stood on, in the file's frame: the retarget puts that floor at the
/// robot's z = 0). Throws std::runtime_error naming the file when it cannot be read or holds no
/// whole box.
std::vector<TrueBox> read_true_boxes(const std::string& obj_path, double scale, double floor_m = 0);

/// Where the floor the capture stood on is in its true scene's frame (`unscaled`: read at scale 1,
/// floor 0): the human's floor ankle height less how high its planted ankles rest above the true
/// tops they stand on (median; a person's ankle rests as high over any surface). 0 where no planted
/// ankle is over a box. A capture whose floor differs from the file's z = 0 (a mat the file does
/// not hold) shifts every rebuilt top by that much, scaled.
double capture_floor_height(const std::vector<TrueBox>& unscaled,
                            const std::array<std::vector<Eigen::Vector3d>, 2>& planted_ankles_m, double floor_ankle_m);

/// How one true box was rebuilt.
struct BoxScore {
  double true_top_m = 0;
  double stood_s = 0;      ///< how long a planted foot stood on its top
  int rebuilt = -1;        ///< index of the terrain box over it (most footprint overlap), or -1
  double top_error_m = 0;  ///< rebuilt top - true top
  double precision = 0;    ///< share of the rebuilt footprint on the true box
  double coverage = 0;     ///< share of the true footprint the rebuilt one covers
};

/// Matches every true box with the rebuilt plateau that overlaps it most; `stood_s` from the
/// motion's key-link points (a sole within `foot_tolerance_m` of the top, inside the footprint).
std::vector<BoxScore> score_terrain(const Reconstruction& r, const std::vector<TrueBox>& truth,
                                    double foot_tolerance_m = 0.04);

/// Centre error of the rebuilt object against a true trajectory (per motion frame) over the grasp.
struct ObjectScore {
  double mean_xy_m = 0, mean_3d_m = 0, max_xy_m = 0;
  int frames = 0;
};
ObjectScore score_object(const ObjectModel& object, const std::vector<Eigen::Vector3d>& true_pos_w);

}  // namespace scenebot::scene
