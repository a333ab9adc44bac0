// holosoma's human joint positions: .npy float32 T x 53 x 3, world frame, metres, Z-up, in the
// MOCAP_DEMO_JOINTS order of holosoma's config_types/data_type.py (shared/data/holosoma/JOINT_ORDERS.txt).
#include <cmath>
#include <string>

#include "file_io.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

const std::vector<std::string>& holosoma_mocap_joint_names() {
  static const std::vector<std::string> kNames = {
      "Hips",
      "Spine",
      "Spine1",
      "Neck",
      "Head",
      "LeftShoulder",
      "LeftArm",
      "LeftForeArm",
      "LeftHand",
      "LeftHandThumb1",
      "LeftHandThumb2",
      "LeftHandThumb3",
      "LeftHandIndex1",
      "LeftHandIndex2",
      "LeftHandIndex3",
      "LeftHandMiddle1",
      "LeftHandMiddle2",
      "LeftHandMiddle3",
      "LeftHandRing1",
      "LeftHandRing2",
      "LeftHandRing3",
      "LeftHandPinky1",
      "LeftHandPinky2",
      "LeftHandPinky3",
      "RightShoulder",
      "RightArm",
      "RightForeArm",
      "RightHand",
      "RightHandThumb1",
      "RightHandThumb2",
      "RightHandThumb3",
      "RightHandIndex1",
      "RightHandIndex2",
      "RightHandIndex3",
      "RightHandMiddle1",
      "RightHandMiddle2",
      "RightHandMiddle3",
      "RightHandRing1",
      "RightHandRing2",
      "RightHandRing3",
      "RightHandPinky1",
      "RightHandPinky2",
      "RightHandPinky3",
      "LeftUpLeg",
      "LeftLeg",
      "LeftFoot",
      "LeftToeBase",
      "RightUpLeg",
      "RightLeg",
      "RightFoot",
      "RightToeBase",
      "LeftFootMod",
      "RightFootMod",
  };
  return kNames;
}

HumanMotion read_holosoma_npy(const std::string& path, double fps) {
  const NpyArray a = read_npy(path);
  const std::vector<std::string>& names = holosoma_mocap_joint_names();
  if (a.dtype != "<f4" && a.dtype != "<f8") throw FormatError(path + ": dtype " + a.dtype + ", expected float32");
  if (a.shape.size() != 3 || a.shape[0] == 0 || a.shape[1] != names.size() || a.shape[2] != 3) {
    std::string shape;
    for (const std::size_t d : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    throw FormatError(path + ": shape (" + shape + "), expected (T, " + std::to_string(names.size()) + ", 3)");
  }
  HumanMotion m;
  m.fps = fps;
  m.joint_names = names;  // no hierarchy in the file: parents stay empty
  const std::size_t frames = a.shape[0], nj = names.size();
  m.positions.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    m.positions[f].reserve(nj);
    for (std::size_t j = 0; j < nj; ++j) {
      const double* p = a.data.data() + (f * nj + j) * 3;
      m.positions[f].emplace_back(p[0], p[1], p[2]);
    }
  }
  m.validate(path);
  return m;
}

}  // namespace scenebot::motion
