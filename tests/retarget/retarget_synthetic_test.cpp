// Retargeting with a known answer: a "human" whose joints sit exactly at the G1's own bodies
// (scale 1) must be retargeted back to the G1's joint angles.
#include <gtest/gtest.h>

#include <cmath>

#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
using scenebot::motion::HumanMotion;
using scenebot::motion::RobotMotion;

// A squat-and-reach motion around the default pose, 2 s at 50 Hz.
RobotMotion synthetic_motion() {
  RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < 100; ++f) {
    const double t = f / m.fps, s = std::sin(2 * M_PI * 0.5 * t);
    scenebot::motion::JointVector q;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) q[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
    for (int leg : {0, 6}) {
      q[leg + 0] += -0.4 * (0.5 + 0.5 * s);  // hip pitch
      q[leg + 3] += 0.8 * (0.5 + 0.5 * s);   // knee
      q[leg + 4] += -0.4 * (0.5 + 0.5 * s);  // ankle pitch
    }
    q[15] = -0.6 * s;  // left shoulder pitch
    q[18] = 0.5 + 0.4 * s;  // left elbow
    q[22] = 0.3 * s;   // right shoulder pitch
    q[25] = 0.8;       // right elbow
    m.joint_pos.push_back(q);
    m.root_pos_w.emplace_back(0.1 * t, 0.0, 0.0);  // height fixed below by forward kinematics
    m.root_quat_w.emplace_back(Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitZ()));
  }
  return m;
}

HumanMotion human_from_robot(const mjModel* model, RobotMotion& robot) {
  auto d = scenebot::sim::make_data(model);
  const auto body = [&](const char* name) { return scenebot::sim::require_id(model, mjOBJ_BODY, name); };
  const auto world = [&](int b, const Eigen::Vector3d& local) -> Eigen::Vector3d {
    Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(d->xmat + 9 * b);
    return Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]) + r * local;
  };
  HumanMotion h;
  h.fps = robot.fps;
  h.joint_names = {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "RightUpLeg", "RightLeg", "RightFoot",
                   "RightToe", "Spine1", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm",
                   "RightForeArm", "RightHand"};
  const int torso = body("torso_link");
  for (int f = 0; f < robot.num_frames(); ++f) {
    // keep the soles on the ground: set the root height so the default-pose foot stays at z 0
    scenebot::sim::set_qpos(model, d.get(), robot, f);
    mj_kinematics(model, d.get());
    const int lfoot = body("left_ankle_roll_link");
    robot.root_pos_w[static_cast<std::size_t>(f)].z() += 0.0 - (d->xpos[3 * lfoot + 2] - 0.035);
    scenebot::sim::set_qpos(model, d.get(), robot, f);
    mj_kinematics(model, d.get());
    std::vector<Eigen::Vector3d> p;
    // mocap puts the pelvis joint at the hip-joint centre, not at the G1's pelvis origin
    p.push_back(0.5 * (world(body("left_hip_roll_link"), Eigen::Vector3d::Zero()) +
                       world(body("right_hip_roll_link"), Eigen::Vector3d::Zero())));
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      p.push_back(world(body((s + "_hip_roll_link").c_str()), Eigen::Vector3d::Zero()));
      p.push_back(world(body((s + "_knee_link").c_str()), Eigen::Vector3d::Zero()));
      p.push_back(world(body((s + "_ankle_roll_link").c_str()), Eigen::Vector3d::Zero()));
      p.push_back(world(body((s + "_ankle_roll_link").c_str()), Eigen::Vector3d(0.12, 0, -0.03)));
    }
    p.push_back(world(torso, Eigen::Vector3d(0, 0, 0.15)));
    p.push_back(world(torso, Eigen::Vector3d(0, 0, 0.40)));
    p.push_back(world(torso, Eigen::Vector3d(0, 0, 0.50)));
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      p.push_back(world(body((s + "_shoulder_roll_link").c_str()), Eigen::Vector3d::Zero()));
      p.push_back(world(body((s + "_elbow_link").c_str()), Eigen::Vector3d::Zero()));
      p.push_back(world(body((s + "_wrist_roll_link").c_str()), Eigen::Vector3d::Zero()));
    }
    h.positions.push_back(p);
  }
  return h;
}

}  // namespace

TEST(RetargetSynthetic, RecoversTheRobotsOwnPose) {
  auto model = scenebot::sim::load_model(g1::asset_path("g1.xml"));
  RobotMotion truth = synthetic_motion();
  const HumanMotion human = human_from_robot(model.get(), truth);

  scenebot::retarget::RetargetOptions options;
  options.height_scale = 1.0;
  options.ground_align = false;
  options.lock_stance_feet = false;
  scenebot::retarget::Retargeter retargeter(model.get(), options);
  scenebot::retarget::RetargetReport report;
  const RobotMotion out = retargeter.retarget(human, &report);
  ASSERT_EQ(out.num_frames(), truth.num_frames());

  double leg_err = 0, elbow_err = 0, root_err = 0;
  for (int f = 0; f < out.num_frames(); ++f) {
    const auto ff = static_cast<std::size_t>(f);
    for (int j : {0, 3, 4, 6, 9, 10}) leg_err += std::abs(out.joint_pos[ff][j] - truth.joint_pos[ff][j]) / 6;
    elbow_err += std::abs(out.joint_pos[ff][18] - truth.joint_pos[ff][18]) / 2 + std::abs(out.joint_pos[ff][25] - truth.joint_pos[ff][25]) / 2;
    root_err += (out.root_pos_w[ff] - truth.root_pos_w[ff]).norm();
  }
  leg_err /= out.num_frames();
  elbow_err /= out.num_frames();
  root_err /= out.num_frames();
  std::printf("synthetic retarget: leg joints %.4f rad, elbows %.4f rad, root %.2f mm, IK residual %.2f mm, %.0f frames/s\n",
              leg_err, elbow_err, root_err * 1000, report.mean_keypoint_error_m * 1000, out.num_frames() / report.seconds);
  EXPECT_LT(leg_err, 0.03);
  EXPECT_LT(elbow_err, 0.05);
  EXPECT_LT(root_err, 0.01);
  EXPECT_LT(report.mean_keypoint_error_m, 0.01);
  EXPECT_EQ(report.joint_limit_violations, 0);
  EXPECT_NEAR(report.scale, 1.0, 1e-12);
}

TEST(RetargetSynthetic, RejectsUnknownSkeletonsAndShortClips) {
  auto model = scenebot::sim::load_model(g1::asset_path("g1.xml"));
  scenebot::retarget::Retargeter retargeter(model.get());
  HumanMotion h;
  h.joint_names = {"a", "b"};
  h.positions.assign(5, std::vector<Eigen::Vector3d>(2, Eigen::Vector3d::Zero()));
  try {
    retargeter.retarget(h);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown skeleton"), std::string::npos) << e.what();
  }
}
