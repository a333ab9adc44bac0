#pragma once
// Readers and writers for every motion format SceneBot meets (shared/data/README.md gives each).
// Readers validate everything and throw FormatError naming the file and the line or byte offset.
// Writers go through a temporary file and a rename: a failed write leaves no partial output.
// parse_* functions take the bytes in memory (fuzz targets call them).

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "scenebot/motion/motion.hpp"

namespace scenebot::motion {

// --- BVH ---------------------------------------------------------------------------------------

enum class BvhChannel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::string name;            ///< "End Site" joints get "<parent>_end"
  int parent = -1;
  Eigen::Vector3d offset{0, 0, 0};  ///< file units
  std::vector<BvhChannel> channels;
  bool end_site = false;
};

struct BvhClip {
  std::vector<BvhJoint> joints;  ///< in file order (parents before children)
  double frame_time_s = 0;
  /// motion(frame, channel) in file units and degrees, channels in joint order.
  Eigen::MatrixXd motion;
  int num_frames() const { return static_cast<int>(motion.rows()); }
};

BvhClip parse_bvh(std::string_view text, const std::string& source);
BvhClip read_bvh(const std::string& path);

struct BvhImport {
  double scale = 0.01;      ///< file units to metres (LAFAN1: centimetres)
  bool y_up = true;         ///< convert +Y-up to Z-up with (x, y, z) -> (x, -z, y)
  bool end_sites = true;    ///< include End Sites as joints
};
/// Forward kinematics of the BVH skeleton: world positions and orientations of every joint.
/// Local rotation = product of the channel rotations in channel order; a position channel
/// replaces the offset's component (root and non-root joints alike).
HumanMotion bvh_to_human(const BvhClip& clip, const BvhImport& options = {});

// --- Unitree G1 CSV: no header, 36 columns: root xyz, root quat x y z w, 29 joints -------------

RobotMotion parse_g1_csv(std::string_view text, const std::string& source, double fps);
RobotMotion read_g1_csv(const std::string& path, double fps);
/// Same layout; numbers printed with enough digits to round-trip doubles exactly.
void write_g1_csv(const RobotMotion& motion, const std::string& path);

// --- numpy .npy / .npz ---------------------------------------------------------------------------

/// One numpy array. Numeric data is held as double (exact for f4, f8 and integers up to 2^53);
/// `dtype` keeps the stored type so a round trip writes the same bytes. Unicode arrays ('<U…')
/// keep their values in `strings`.
struct NpyArray {
  std::string dtype;                 ///< numpy descr, e.g. "<f4", "<f8", "<i8", "<U32"
  std::vector<std::size_t> shape;
  std::vector<double> data;          ///< C order
  std::vector<std::string> strings;  ///< for unicode arrays
  std::size_t size() const;
};

NpyArray parse_npy(const std::uint8_t* bytes, std::size_t size, const std::string& source);
NpyArray read_npy(const std::string& path);
std::vector<std::uint8_t> encode_npy(const NpyArray& array);
void write_npy(const NpyArray& array, const std::string& path);
/// npz = zip of .npy (libzip); keys without the ".npy" suffix.
std::map<std::string, NpyArray> read_npz(const std::string& path);
void write_npz(const std::map<std::string, NpyArray>& arrays, const std::string& path);

// --- BeyondMimic / holosoma npz ------------------------------------------------------------------

/// Reads a robot motion from an npz in the BeyondMimic layout (fps, joint_pos N x 29, body_pos_w,
/// body_quat_w: the root is body 0) or holosoma's (joint_pos N x 36 = root xyz, quat wxyz, 29 joints).
RobotMotion read_motion_npz(const std::string& path);
/// Writes the BeyondMimic layout: fps, joint_pos, joint_vel, body_pos_w, body_quat_w (wxyz),
/// body_lin_vel_w, body_ang_vel_w (float32), plus body_names.
void write_motion_npz(const RobotMotion& motion, const BodyTrajectories& bodies, const std::string& path);
/// The object pose of a holosoma "_w_obj" npz (object_pos_w, object_quat_w wxyz), if present.
bool read_object_npz(const std::string& path, ObjectTrack& out);

// --- holosoma joint positions (.npy, T x 53 x 3, MOCAP_DEMO_JOINTS order) -----------------------

/// The 53 joint names of holosoma's MOCAP_DEMO_JOINTS, in file order.
const std::vector<std::string>& holosoma_mocap_joint_names();
HumanMotion read_holosoma_npy(const std::string& path, double fps = 120.0);

// --- OMOMO torch zip (.pt): float32 T x 591 at 30 fps --------------------------------------------

/// The 52 SMPL-H joint names of holosoma's SMPLH_DEMO_JOINTS, in column order.
const std::vector<std::string>& smplh_joint_names();
/// Joints from columns 162-317, object from 318-324 (quaternion stored x y z w).
HumanMotion read_omomo_pt(const std::string& path, ObjectTrack* object = nullptr, double fps = 30.0);

}  // namespace scenebot::motion
