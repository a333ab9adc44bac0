// Retargeting on the real data in shared/data, against other retargets of the same clips.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "scenebot/core/data.hpp"
#include "scenebot/motion/formats.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
namespace rt = scenebot::retarget;
using scenebot::motion::RobotMotion;

#define REQUIRE_DATA(var, relative)                                                                  \
  const auto var = scenebot::data::shared_data_file(relative);                                       \
  if (!var) GTEST_SKIP() << "shared data file " << (relative) << " not found (set SCENEBOT_DATA to " \
                                                                   "the shared/data folder)"

const char* const kKeyBodies[] = {"left_knee_link",  "right_knee_link",     "left_ankle_roll_link", "right_ankle_roll_link",
                                  "left_elbow_link", "right_elbow_link",    "left_wrist_yaw_link",  "right_wrist_yaw_link",
                                  "torso_link",      "left_hip_roll_link", "right_hip_roll_link"};

struct Comparison {
  double joint_rad = 0;       // mean |q - q_ref|
  double local_m = 0;         // key bodies in the pelvis frame
  double world_m = 0;         // key bodies in the world
  int frames = 0;
};

// Compares two G1 motions frame by frame over their common length.
Comparison compare(const mjModel* model, const RobotMotion& a, const RobotMotion& b) {
  const auto fa = scenebot::sim::forward_kinematics(model, a);
  const auto fb = scenebot::sim::forward_kinematics(model, b);
  std::vector<std::size_t> idx;
  for (const char* name : kKeyBodies) {
    for (std::size_t i = 0; i < fa.body_names.size(); ++i) {
      if (fa.body_names[i] == name) idx.push_back(i);
    }
  }
  const std::size_t pelvis = 0;  // body 1 of the model = pelvis
  Comparison c;
  c.frames = std::min(a.num_frames(), b.num_frames());
  for (int f = 0; f < c.frames; ++f) {
    const auto ff = static_cast<std::size_t>(f);
    c.joint_rad += (a.joint_pos[ff] - b.joint_pos[ff]).cwiseAbs().mean();
    const Eigen::Quaterniond qa = fa.quat_w[ff][pelvis], qb = fb.quat_w[ff][pelvis];
    for (std::size_t i : idx) {
      const Eigen::Vector3d la = qa.conjugate() * (fa.pos_w[ff][i] - fa.pos_w[ff][pelvis]);
      const Eigen::Vector3d lb = qb.conjugate() * (fb.pos_w[ff][i] - fb.pos_w[ff][pelvis]);
      c.local_m += (la - lb).norm() / static_cast<double>(idx.size());
      c.world_m += (fa.pos_w[ff][i] - fb.pos_w[ff][i]).norm() / static_cast<double>(idx.size());
    }
  }
  c.joint_rad /= c.frames;
  c.local_m /= c.frames;
  c.world_m /= c.frames;
  return c;
}

class RetargetData : public testing::Test {
 protected:
  void SetUp() override { model_ = scenebot::sim::load_model(g1::asset_path("g1.xml")); }
  scenebot::sim::ModelPtr model_;
};

void print_report(const char* what, const rt::RetargetReport& r) {
  std::printf("%s: %d frames, scale %.3f, IK residual %.1f mm, limit violations %d, stance slide mean %.2f max %.2f mm, "
              "lowest sole %+.1f mm, jitter %.1f rad/s^2, %d plants released, %.0f frames/s\n",
              what, r.frames, r.scale, r.mean_keypoint_error_m * 1000, r.joint_limit_violations,
              r.mean_stance_slide_m * 1000, r.max_stance_slide_m * 1000, r.lowest_sole_m * 1000, r.jitter_rad_s2,
              r.released_plants, r.frames / r.seconds);
  for (const auto& [body, err] : r.body_error_m) std::printf("    %-26s %.1f mm\n", body.c_str(), err * 1000);
}

}  // namespace

// LAFAN1 walk1_subject1, first 18 frames: ours against Unitree's own retarget of the same frames.
TEST_F(RetargetData, BvhExcerptAgreesWithUnitreesRetarget) {
  REQUIRE_DATA(bvh, "lafan1_bvh/walk1_subject1_excerpt18.bvh");
  REQUIRE_DATA(csv, "g1_lafan1_csv/walk1_subject1.csv");
  const auto human = scenebot::motion::bvh_to_human(scenebot::motion::read_bvh(*bvh));
  rt::RetargetOptions options;
  options.fps = 30.0;  // Unitree's rate: frames line up one to one
  rt::Retargeter retargeter(model_.get(), options);
  rt::RetargetReport report;
  const RobotMotion ours = retargeter.retarget(human, &report);
  print_report("walk1 excerpt", report);
  RobotMotion unitree = scenebot::motion::read_g1_csv(*csv, 30.0);
  ASSERT_EQ(ours.num_frames(), 18);
  const Comparison c = compare(model_.get(), ours, unitree);
  std::printf("walk1 excerpt vs Unitree: joint %.3f rad, key bodies in the pelvis frame %.1f mm\n", c.joint_rad,
              c.local_m * 1000);
  // Unitree's retarget walks with more knee flexion than the human does (knee 0.84 vs the
  // human's ~0.3 rad in these frames) and tracks hand orientation (wrist roll): we follow the
  // human, so agreement is bounded, not exact.
  EXPECT_LT(c.joint_rad, 0.25);
  EXPECT_LT(c.local_m, 0.09);
  EXPECT_EQ(report.joint_limit_violations, 0);
  EXPECT_LT(report.max_stance_slide_m, 0.01);
  EXPECT_GT(report.lowest_sole_m, -0.001);  // nothing sunk
  EXPECT_LT(report.lowest_sole_m, 0.02);    // nothing floating
}

// Human climbing onto boxes (holosoma mocap joints, 120 fps): limits and planted feet.
TEST_F(RetargetData, ClimbClipHasNoLimitViolationsAndPlantedFeetHold) {
  REQUIRE_DATA(npy, "holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy");
  const auto human = scenebot::motion::read_holosoma_npy(*npy, 120.0);
  rt::Retargeter retargeter(model_.get());
  rt::RetargetReport report;
  const RobotMotion out = retargeter.retarget(human, &report);
  print_report("climb", report);
  EXPECT_GT(out.num_frames(), 900);
  EXPECT_EQ(report.joint_limit_violations, 0);
  EXPECT_LT(report.max_stance_slide_m, 0.01);
  EXPECT_GT(report.lowest_sole_m, -0.001);
  const int planted = static_cast<int>(std::count(report.stance[0].begin(), report.stance[0].end(), true));
  EXPECT_GT(planted, out.num_frames() / 4) << "the left foot is planted for most of a climb";
}

// OMOMO sub3 large box: ours from the human SMPL-H joints against holosoma's G1 retarget.
TEST_F(RetargetData, OmomoBoxCarryAgreesWithHolosomasRetarget) {
  REQUIRE_DATA(pt, "holosoma/omomo/sub3_largebox_003.pt");
  REQUIRE_DATA(npz, "holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz");
  const auto human = scenebot::motion::read_omomo_pt(*pt);
  rt::Retargeter retargeter(model_.get());
  rt::RetargetReport report;
  const RobotMotion ours = retargeter.retarget(human, &report);
  print_report("omomo sub3", report);
  const RobotMotion theirs = scenebot::motion::read_motion_npz(*npz);
  const Comparison c = compare(model_.get(), ours, theirs);
  std::printf("omomo sub3 vs holosoma (%d frames): joint %.3f rad, key bodies world %.1f mm, pelvis frame %.1f mm\n",
              c.frames, c.joint_rad, c.world_m * 1000, c.local_m * 1000);
  EXPECT_GT(c.frames, 300);
  EXPECT_LT(c.world_m, 0.12);
  EXPECT_LT(c.local_m, 0.10);
  EXPECT_LT(c.joint_rad, 0.25);
  EXPECT_LT(report.max_stance_slide_m, 0.01);
  EXPECT_EQ(report.joint_limit_violations, 0);
}
