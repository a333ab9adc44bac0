#pragma once
// Kinematic retargeting of human motion to the G1 by inverse kinematics on our MJCF, with
// MuJoCo's kinematics and Jacobians. GMR's recipe (body pairs, height scaling, an orientation
// stage then a position stage) plus what GMR's users ask for: temporal smoothness (a velocity
// term in the IK, warm starts), ground alignment (stance ankles at the robot's standing height,
// no sole below the ground), stance feet locked in place (no sliding), joint limits enforced.
// Orientation targets come from bone directions, so joint-position inputs (holosoma mocap,
// OMOMO's SMPL-H joints) and BVH use one code path.

#include <mujoco/mujoco.h>

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "scenebot/motion/motion.hpp"

namespace scenebot::retarget {

/// Human skeleton conventions the retargeter knows, detected from joint names.
enum class Skeleton { kLafan1Bvh, kSmplh, kHolosomaMocap };

/// Canonical human keypoints, named for the anatomy (not any file format).
enum Keypoint : int {
  kPelvis,
  kLeftHip,
  kLeftKnee,
  kLeftAnkle,
  kLeftToe,
  kRightHip,
  kRightKnee,
  kRightAnkle,
  kRightToe,
  kSpine,
  kNeck,
  kHead,
  kLeftShoulder,
  kLeftElbow,
  kLeftWrist,
  kRightShoulder,
  kRightElbow,
  kRightWrist,
  kNumKeypoints
};

/// Which source joint is each keypoint; throws std::invalid_argument naming a missing joint.
std::array<int, kNumKeypoints> keypoint_indices(const motion::HumanMotion& human, Skeleton skeleton);
/// Throws std::invalid_argument when the names match no known skeleton.
Skeleton detect_skeleton(const motion::HumanMotion& human);
const char* to_string(Skeleton skeleton);

struct RetargetOptions {
  double fps = 50.0;                                  ///< output rate
  int first_frame_iterations = 30;                    ///< Gauss-Newton iterations from the default pose
  int iterations = 4;                                 ///< per frame, warm-started from the previous frame
  double damping = 1e-4;                              ///< Levenberg-Marquardt damping
  double smooth_weight = 0.3;                         ///< on joint-angle change per frame (1/rad): jitter suppression
  double posture_weight = 0.02;                       ///< towards the default pose (1/rad): resolves redundancy
  double height_scale = 0.0;                          ///< human -> robot; 0: robot leg length / human leg length
  bool lock_stance_feet = true;                       ///< hold a stance foot where its stance began
  bool ground_align = true;                           ///< no sole below the ground; stance ankles at standing height
  double stance_enter_speed_m_s = 0.25;               ///< human ankle speed (scaled) below which a foot is planted
  double stance_exit_speed_m_s = 0.45;                ///< ... and above which it lifts off (hysteresis)
  double stance_height_m = 0.03;                      ///< ... and within this of its local support height
  double stance_release_m = 0.06;                     ///< a plant ends when the human ankle leaves its spot by this
  double stance_hold_m = 0.008;                       ///< ... or when the IK cannot hold the robot's ankle within this
  int stance_min_frames = 3;                          ///< shorter plants are ignored
  std::function<void(int done, int total)> progress;  ///< called per output frame (may be empty)
};

/// What a retarget did, for people (the CLI prints it) and tests.
struct RetargetReport {
  Skeleton skeleton = Skeleton::kLafan1Bvh;
  int frames = 0;
  double duration_s = 0;
  double scale = 0;                ///< human -> robot
  int joint_limit_violations = 0;  ///< joint samples outside the model's ranges (should be 0)
  double mean_stance_slide_m = 0;  ///< per frame, horizontal sole motion of planted feet
  double max_stance_slide_m = 0;
  double lowest_sole_m = 0;                                  ///< lowest sole point over the clip (0 = on the ground)
  double mean_keypoint_error_m = 0;                          ///< IK residual over the position targets
  std::vector<std::pair<std::string, double>> body_error_m;  ///< mean residual per robot body
  double jitter_rad_s2 = 0;                                  ///< mean |joint acceleration|
  double seconds = 0;                                        ///< wall time of the retarget
  int released_plants = 0;                                   ///< plants ended because the robot could not hold them
  /// stance[foot][frame]: 0 left, 1 right (the plants that were held)
  std::array<std::vector<bool>, 2> stance;
  /// The human's planted ankle height taken for the floor's (its 10th percentile), in the input's
  /// metres: the ground alignment puts it at the G1's standing ankle height.
  double floor_ankle_m = 0;
  /// The human's ankles where the plants were detected, per foot, in the input's metres and frame
  /// (a true scene of the capture is in that frame: scene::capture_floor_height).
  std::array<std::vector<Eigen::Vector3d>, 2> planted_ankles_m;
};

class Retargeter final {
 public:
  /// `model` is our G1 (common/assets/g1.xml or a scene that includes it); kept by pointer.
  explicit Retargeter(const mjModel* model, RetargetOptions options = {});
  Retargeter(const Retargeter&) = delete;
  Retargeter& operator=(const Retargeter&) = delete;
  ~Retargeter();

  /// Retargets a whole clip; throws std::invalid_argument for unusable input (too few frames,
  /// NaN, an unknown skeleton).
  motion::RobotMotion retarget(const motion::HumanMotion& human, RetargetReport* report = nullptr);

 private:
  struct Impl;
  Impl* impl_;
};

/// Quality figures of any G1 motion: lowest sole point, joint-limit violations, and the slide
/// of feet over the given stance masks (empty masks: frames where a sole is within 2 cm of the
/// clip's lowest sole height and moves slower than 0.3 m/s).
struct MotionQuality {
  int joint_limit_violations = 0;
  double lowest_sole_m = 0;
  double mean_stance_slide_m = 0;
  double max_stance_slide_m = 0;
  int stance_frames = 0;
};
MotionQuality measure_quality(const mjModel* model, const motion::RobotMotion& motion,
                              const std::array<std::vector<bool>, 2>* stance = nullptr);

}  // namespace scenebot::retarget
