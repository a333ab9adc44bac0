// Name tables: which joint of each known skeleton plays each canonical keypoint.
#include <stdexcept>
#include <string>

#include "scenebot/retarget/retargeter.hpp"

namespace scenebot::retarget {
namespace {

using Names = std::array<const char*, kNumKeypoints>;

// Order: pelvis, l hip, l knee, l ankle, l toe, r hip, r knee, r ankle, r toe, spine, neck, head,
//        l shoulder, l elbow, l wrist, r shoulder, r elbow, r wrist.
constexpr Names kLafan1 = {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "RightUpLeg", "RightLeg",
                           "RightFoot", "RightToe", "Spine1", "Neck", "Head", "LeftArm", "LeftForeArm",
                           "LeftHand", "RightArm", "RightForeArm", "RightHand"};
constexpr Names kSmplh = {"Pelvis", "L_Hip", "L_Knee", "L_Ankle", "L_Toe", "R_Hip", "R_Knee", "R_Ankle", "R_Toe",
                          "Spine", "Neck", "Head", "L_Shoulder", "L_Elbow", "L_Wrist", "R_Shoulder", "R_Elbow",
                          "R_Wrist"};
constexpr Names kHolosoma = {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg",
                             "RightFoot", "RightToeBase", "Spine1", "Neck", "Head", "LeftArm", "LeftForeArm",
                             "LeftHand", "RightArm", "RightForeArm", "RightHand"};

const Names& names_of(Skeleton s) {
  switch (s) {
    case Skeleton::kLafan1Bvh: return kLafan1;
    case Skeleton::kSmplh: return kSmplh;
    case Skeleton::kHolosomaMocap: return kHolosoma;
  }
  throw std::logic_error("unknown skeleton");
}

bool has_all(const motion::HumanMotion& human, const Names& names) {
  for (const char* n : names) {
    if (human.index_of(n) < 0) return false;
  }
  return true;
}

}  // namespace

const char* to_string(Skeleton skeleton) {
  switch (skeleton) {
    case Skeleton::kLafan1Bvh: return "LAFAN1 BVH";
    case Skeleton::kSmplh: return "SMPL-H joints";
    case Skeleton::kHolosomaMocap: return "holosoma mocap joints";
  }
  return "?";
}

Skeleton detect_skeleton(const motion::HumanMotion& human) {
  for (Skeleton s : {Skeleton::kLafan1Bvh, Skeleton::kHolosomaMocap, Skeleton::kSmplh}) {
    if (has_all(human, names_of(s))) return s;
  }
  throw std::invalid_argument(
      "unknown skeleton: the joint names match none of LAFAN1 BVH, SMPL-H or holosoma mocap (first joint '" +
      (human.joint_names.empty() ? std::string("none") : human.joint_names.front()) + "')");
}

std::array<int, kNumKeypoints> keypoint_indices(const motion::HumanMotion& human, Skeleton skeleton) {
  std::array<int, kNumKeypoints> out{};
  const Names& names = names_of(skeleton);
  for (int k = 0; k < kNumKeypoints; ++k) {
    out[static_cast<std::size_t>(k)] = human.index_of(names[static_cast<std::size_t>(k)]);
    if (out[static_cast<std::size_t>(k)] < 0) {
      throw std::invalid_argument(std::string(to_string(skeleton)) + ": no joint named '" +
                                  names[static_cast<std::size_t>(k)] + "'");
    }
  }
  return out;
}

}  // namespace scenebot::retarget
