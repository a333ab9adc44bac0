// Tests of the G1 29-DoF model asset (common/assets/g1.xml, g1_flat.xml) against the public
// reference figures (shared/reference/g1_joints.md, g1_body_tree.txt). Uses only MuJoCo's C API
// and GoogleTest. SCENEBOT_ASSET_DIR is a string literal: the absolute path of common/assets.

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/stand_controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#ifndef SCENEBOT_ASSET_DIR
#error "SCENEBOT_ASSET_DIR must be defined (absolute path of common/assets)"
#endif

namespace {

constexpr int kNumJoints = 29;
constexpr double kPi = 3.14159265358979323846;

// Reference joint table (g1_joints.md), Unitree motor order 0..28.
struct JointRef {
  const char* name;     // joint name in the model ("<name>_joint"), actuator = name without suffix
  double lo, hi;        // range [rad]
  double tau_max;       // effort limit, UM column [N m]
  double armature;      // [kg m^2]
  double kp, kd;        // rl_gym column
};

constexpr std::array<JointRef, kNumJoints> kJoints = {{
    {"left_hip_pitch", -2.5307, 2.8798, 88, 0.010178, 100, 2},
    {"left_hip_roll", -0.5236, 2.9671, 88, 0.025102, 100, 2},
    {"left_hip_yaw", -2.7576, 2.7576, 88, 0.010178, 100, 2},
    {"left_knee", -0.087267, 2.8798, 139, 0.025102, 150, 4},
    {"left_ankle_pitch", -0.87267, 0.5236, 50, 0.007219, 40, 2},
    {"left_ankle_roll", -0.2618, 0.2618, 50, 0.007219, 40, 2},
    {"right_hip_pitch", -2.5307, 2.8798, 88, 0.010178, 100, 2},
    {"right_hip_roll", -2.9671, 0.5236, 88, 0.025102, 100, 2},
    {"right_hip_yaw", -2.7576, 2.7576, 88, 0.010178, 100, 2},
    {"right_knee", -0.087267, 2.8798, 139, 0.025102, 150, 4},
    {"right_ankle_pitch", -0.87267, 0.5236, 50, 0.007219, 40, 2},
    {"right_ankle_roll", -0.2618, 0.2618, 50, 0.007219, 40, 2},
    {"waist_yaw", -2.618, 2.618, 88, 0.010178, 300, 3},
    {"waist_roll", -0.52, 0.52, 50, 0.007219, 300, 3},
    {"waist_pitch", -0.52, 0.52, 50, 0.007219, 300, 3},
    {"left_shoulder_pitch", -3.0892, 2.6704, 25, 0.003610, 100, 2},
    {"left_shoulder_roll", -1.5882, 2.2515, 25, 0.003610, 100, 2},
    {"left_shoulder_yaw", -2.618, 2.618, 25, 0.003610, 50, 2},
    {"left_elbow", -1.0472, 2.0944, 25, 0.003610, 50, 2},
    {"left_wrist_roll", -1.97222, 1.97222, 25, 0.003610, 20, 1},
    {"left_wrist_pitch", -1.61443, 1.61443, 5, 0.004250, 20, 1},
    {"left_wrist_yaw", -1.61443, 1.61443, 5, 0.004250, 20, 1},
    {"right_shoulder_pitch", -3.0892, 2.6704, 25, 0.003610, 100, 2},
    {"right_shoulder_roll", -2.2515, 1.5882, 25, 0.003610, 100, 2},
    {"right_shoulder_yaw", -2.618, 2.618, 25, 0.003610, 50, 2},
    {"right_elbow", -1.0472, 2.0944, 25, 0.003610, 50, 2},
    {"right_wrist_roll", -1.97222, 1.97222, 25, 0.003610, 20, 1},
    {"right_wrist_pitch", -1.61443, 1.61443, 5, 0.004250, 20, 1},
    {"right_wrist_yaw", -1.61443, 1.61443, 5, 0.004250, 20, 1},
}};

// Default standing pose (Unitree RL deploy): legs {-0.1, 0, 0, 0.3, -0.2, 0}, all others 0.
constexpr std::array<double, kNumJoints> kDefaultPose = {
    -0.1, 0, 0, 0.3, -0.2, 0,  -0.1, 0, 0, 0.3, -0.2, 0,  0, 0, 0,
    0, 0, 0, 0, 0, 0, 0,       0, 0, 0, 0, 0, 0, 0};

using scenebot::sim::DataPtr;
using scenebot::sim::ModelPtr;

ModelPtr Load(const char* file) {
  const std::string path = std::string(SCENEBOT_ASSET_DIR) + "/" + file;
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  EXPECT_NE(m, nullptr) << "cannot load " << path << ": " << error;
  return ModelPtr(m);
}

int Id(const mjModel* m, mjtObj type, const std::string& name) {
  return mj_name2id(m, type, name.c_str());
}

// Resets to keyframe "default" and runs mj_forward.
DataPtr DefaultPose(const mjModel* m) {
  DataPtr d(mj_makeData(m));
  const int key = Id(m, mjOBJ_KEY, "default");
  EXPECT_GE(key, 0) << "keyframe 'default' missing";
  mj_resetDataKeyframe(m, d.get(), std::max(key, 0));
  mj_forward(m, d.get());
  return d;
}

// World-frame corners of a box geom.
std::array<std::array<double, 3>, 8> BoxCorners(const mjModel* m, const mjData* d, int g) {
  std::array<std::array<double, 3>, 8> out{};
  for (int c = 0; c < 8; ++c) {
    const mjtNum local[3] = {(c & 1 ? 1 : -1) * m->geom_size[3 * g],
                             (c & 2 ? 1 : -1) * m->geom_size[3 * g + 1],
                             (c & 4 ? 1 : -1) * m->geom_size[3 * g + 2]};
    mjtNum world[3];
    mju_rotVecMat(world, local, d->geom_xmat + 9 * g);
    for (int k = 0; k < 3; ++k) out[c][k] = world[k] + d->geom_xpos[3 * g + k];
  }
  return out;
}

const char* const kFootGeoms[2] = {"left_foot_collision", "right_foot_collision"};
const char* const kFootSites[2] = {"left_foot_site", "right_foot_site"};

TEST(G1Model, JointsInMotorOrderWithReferenceRanges) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  ASSERT_EQ(m->njnt, 1 + kNumJoints);
  ASSERT_EQ(m->nq, 7 + kNumJoints);
  ASSERT_EQ(m->nv, 6 + kNumJoints);

  EXPECT_EQ(m->jnt_type[0], mjJNT_FREE);
  EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_JOINT, 0), "floating_base_joint");
  EXPECT_EQ(m->jnt_bodyid[0], Id(m.get(), mjOBJ_BODY, "pelvis"));

  for (int i = 0; i < kNumJoints; ++i) {
    const JointRef& ref = kJoints[i];
    const int j = 1 + i;
    SCOPED_TRACE(ref.name);
    EXPECT_EQ(std::string(mj_id2name(m.get(), mjOBJ_JOINT, j)), std::string(ref.name) + "_joint");
    EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE);
    EXPECT_EQ(m->jnt_qposadr[j], 7 + i);
    EXPECT_EQ(m->jnt_dofadr[j], 6 + i);
    EXPECT_TRUE(m->jnt_limited[j]);
    EXPECT_NEAR(m->jnt_range[2 * j], ref.lo, 1e-4);
    EXPECT_NEAR(m->jnt_range[2 * j + 1], ref.hi, 1e-4);
    EXPECT_NEAR(m->dof_armature[6 + i], ref.armature, 1e-6);
  }
}

TEST(G1Model, MotorActuatorsInMotorOrderWithEffortLimits) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  ASSERT_EQ(m->nu, kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) {
    const JointRef& ref = kJoints[i];
    SCOPED_TRACE(ref.name);
    EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_ACTUATOR, i), ref.name);
    EXPECT_EQ(m->actuator_trntype[i], mjTRN_JOINT);
    EXPECT_EQ(m->actuator_trnid[2 * i], 1 + i);  // drives joint i of the motor order
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * i], 1.0);
    EXPECT_EQ(m->actuator_gaintype[i], mjGAIN_FIXED);  // <motor>: force = gear * ctrl
    EXPECT_EQ(m->actuator_biastype[i], mjBIAS_NONE);
    EXPECT_TRUE(m->actuator_ctrllimited[i]);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * i], -ref.tau_max);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * i + 1], ref.tau_max);
  }
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.005);
}

TEST(G1Model, TotalMass) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  std::printf("G1 total mass: %.4f kg (reference body tree sums to 33.3411 kg)\n", total);
  EXPECT_GE(total, 33.0);
  EXPECT_LE(total, 36.0);
}

TEST(G1Model, KeyBodiesSitesAndSensorsExist) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  for (const char* body : {"pelvis", "torso_link", "left_ankle_roll_link", "right_ankle_roll_link",
                           "left_wrist_yaw_link", "right_wrist_yaw_link"}) {
    EXPECT_GE(Id(m.get(), mjOBJ_BODY, body), 0) << "body " << body;
  }
  const std::pair<const char*, const char*> sites[] = {
      {"imu_pelvis", "pelvis"},
      {"imu_torso", "torso_link"},
      {"lidar", "torso_link"},
      {"left_foot_site", "left_ankle_roll_link"},
      {"right_foot_site", "right_ankle_roll_link"},
      {"left_hand_site", "left_wrist_yaw_link"},
      {"right_hand_site", "right_wrist_yaw_link"},
  };
  for (const auto& [site, body] : sites) {
    const int s = Id(m.get(), mjOBJ_SITE, site);
    ASSERT_GE(s, 0) << "site " << site;
    EXPECT_EQ(m->site_bodyid[s], Id(m.get(), mjOBJ_BODY, body)) << "site " << site;
  }
  for (const char* imu : {"imu_pelvis", "imu_torso"}) {
    const int site = Id(m.get(), mjOBJ_SITE, imu);
    const std::pair<const char*, int> sensors[] = {
        {"_quat", mjSENS_FRAMEQUAT}, {"_gyro", mjSENS_GYRO}, {"_acc", mjSENS_ACCELEROMETER}};
    for (const auto& [suffix, type] : sensors) {
      const std::string name = std::string(imu) + suffix;
      const int s = Id(m.get(), mjOBJ_SENSOR, name);
      ASSERT_GE(s, 0) << "sensor " << name;
      EXPECT_EQ(m->sensor_type[s], type) << name;
      EXPECT_EQ(m->sensor_objtype[s], mjOBJ_SITE) << name;
      EXPECT_EQ(m->sensor_objid[s], site) << name;
    }
  }
  // The lidar sits near the top of the head: above the torso IMU, within the head.
  mjData* d = mj_makeData(m.get());
  mj_forward(m.get(), d);
  EXPECT_GT(d->site_xpos[3 * Id(m.get(), mjOBJ_SITE, "lidar") + 2],
            d->site_xpos[3 * Id(m.get(), mjOBJ_SITE, "imu_torso") + 2] + 0.2);
  mj_deleteData(d);
}

TEST(G1Model, DefaultKeyframeStandsOnTheGround) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  DataPtr d = DefaultPose(m.get());
  for (int i = 0; i < kNumJoints; ++i) EXPECT_DOUBLE_EQ(d->qpos[7 + i], kDefaultPose[i]) << i;
  EXPECT_DOUBLE_EQ(d->qpos[3], 1.0);  // root quaternion 1 0 0 0

  const double pelvis_z = d->xpos[3 * Id(m.get(), mjOBJ_BODY, "pelvis") + 2];
  std::printf("G1 default pose: pelvis z = %.4f m\n", pelvis_z);
  EXPECT_GE(pelvis_z, 0.76);
  EXPECT_LE(pelvis_z, 0.80);

  // Lowest point of every robot collision geom: the feet must be lowest and rest on z = 0.
  double lowest_sole = 1e9;
  for (int f = 0; f < 2; ++f) {
    const char* foot = kFootGeoms[f];
    const int g = Id(m.get(), mjOBJ_GEOM, foot);
    ASSERT_GE(g, 0) << foot;
    ASSERT_EQ(m->geom_type[g], mjGEOM_BOX) << foot;
    double foot_lo = 1e9, foot_hi = -1e9;
    for (const auto& c : BoxCorners(m.get(), d.get(), g)) {
      foot_lo = std::min(foot_lo, c[2]);
      foot_hi = std::max(foot_hi, c[2]);
    }
    // Flat sole: the four bottom corners are level.
    EXPECT_LT(std::fabs(foot_lo), 0.005) << foot << " sole height " << foot_lo;
    lowest_sole = std::min(lowest_sole, foot_lo);
    const int s = Id(m.get(), mjOBJ_SITE, kFootSites[f]);
    ASSERT_GE(s, 0) << kFootSites[f];
    EXPECT_NEAR(d->site_xpos[3 * s + 2], foot_lo, 1e-3) << "foot site not on the sole";
  }
  std::printf("G1 default pose: lowest sole point z = %.5f m\n", lowest_sole);
  EXPECT_LT(std::fabs(lowest_sole), 0.005);
}

TEST(G1Model, CentreOfMassOverSupportRectangle) {
  ModelPtr m = Load("g1.xml");
  ASSERT_TRUE(m);
  DataPtr d = DefaultPose(m.get());
  // Feet are flat and parallel in the default pose, so the support polygon is the xy bounding
  // rectangle of both sole boxes.
  double xlo = 1e9, xhi = -1e9, ylo = 1e9, yhi = -1e9;
  for (const char* foot : kFootGeoms) {
    const int g = Id(m.get(), mjOBJ_GEOM, foot);
    ASSERT_GE(g, 0);
    for (const auto& c : BoxCorners(m.get(), d.get(), g)) {
      xlo = std::min(xlo, c[0]);
      xhi = std::max(xhi, c[0]);
      ylo = std::min(ylo, c[1]);
      yhi = std::max(yhi, c[1]);
    }
  }
  const double cx = d->subtree_com[3 * 0 + 0], cy = d->subtree_com[3 * 0 + 1];  // whole model
  std::printf("G1 default pose: CoM xy = (%.4f, %.4f), support x [%.4f, %.4f] y [%.4f, %.4f]\n",
              cx, cy, xlo, xhi, ylo, yhi);
  EXPECT_GT(cx, xlo);
  EXPECT_LT(cx, xhi);
  EXPECT_GT(cy, ylo);
  EXPECT_LT(cy, yhi);
  // ...and well inside, not on an edge (2 cm margin).
  EXPECT_GT(std::min({cx - xlo, xhi - cx, cy - ylo, yhi - cy}), 0.02);
}

TEST(G1Model, FlatSceneIncludesTheRobot) {
  ModelPtr robot = Load("g1.xml");
  ModelPtr scene = Load("g1_flat.xml");
  ASSERT_TRUE(robot && scene);
  EXPECT_EQ(scene->nq, robot->nq);
  EXPECT_EQ(scene->nu, robot->nu);
  EXPECT_EQ(scene->nkey, robot->nkey);
  const int floor = Id(scene.get(), mjOBJ_GEOM, "floor");
  ASSERT_GE(floor, 0);
  EXPECT_EQ(scene->geom_type[floor], mjGEOM_PLANE);
  EXPECT_EQ(scene->geom_bodyid[floor], 0);
  EXPECT_EQ(Id(robot.get(), mjOBJ_GEOM, "floor"), -1) << "g1.xml must not contain a floor";
  EXPECT_GE(scene->nlight, 1);
}

// PD hold on the flat floor, 10 s, with scenebot::sim::StandController: the rl_gym kp/kd column
// of g1_joints.md plus a centre-of-mass balance term on the ankle targets (plain PD falls forward
// within ~1 s on this model; the controller's header explains why).
TEST(G1Model, PdHoldWithBalanceStandsTenSeconds) {
  ModelPtr m = Load("g1_flat.xml");
  ASSERT_TRUE(m);
  ASSERT_DOUBLE_EQ(m->opt.timestep, 0.005);
  DataPtr d = DefaultPose(m.get());
  mjData* dd = d.get();
  const scenebot::sim::StandController stand(m.get());

  const int torso = Id(m.get(), mjOBJ_BODY, "torso_link");
  const int floor = Id(m.get(), mjOBJ_GEOM, "floor");
  const int lsole = Id(m.get(), mjOBJ_GEOM, "left_foot_collision");
  const int rsole = Id(m.get(), mjOBJ_GEOM, "right_foot_collision");
  ASSERT_TRUE(torso >= 0 && floor >= 0 && lsole >= 0 && rsole >= 0);

  const double z0 = dd->qpos[2];  // free joint position = pelvis origin
  double max_dz = 0, max_tilt_deg = 0, first_fail_t = -1;
  const int steps = static_cast<int>(std::lround(10.0 / m->opt.timestep));
  for (int k = 0; k < steps; ++k) {
    stand.apply(m.get(), dd);  // uses positions from the last mj_step's forward pass
    mj_step(m.get(), dd);

    const double dz = std::fabs(dd->qpos[2] - z0);
    const double tilt_deg =
        std::acos(std::clamp(dd->xmat[9 * torso + 8], -1.0, 1.0)) * 180.0 / kPi;
    max_dz = std::max(max_dz, dz);
    max_tilt_deg = std::max(max_tilt_deg, tilt_deg);
    if (first_fail_t < 0 && (dz > 0.03 || tilt_deg > 10.0)) first_fail_t = dd->time;
    ASSERT_TRUE(std::isfinite(dd->qpos[2])) << "simulation diverged at t=" << dd->time;
  }
  std::printf("G1 PD hold (rl_gym gains + CoM balance), 10 s: max pelvis height "
              "deviation %.4f m, max torso tilt %.2f deg, final pelvis z %.4f m\n",
              max_dz, max_tilt_deg, dd->qpos[2]);
  EXPECT_LT(first_fail_t, 0) << "the robot fell: first at t=" << first_fail_t
                             << " s (pelvis height deviation > 3 cm or torso tilt > 10 deg)";
  EXPECT_LT(max_dz, 0.03) << "pelvis height left the +-3 cm band";
  EXPECT_LT(max_tilt_deg, 10.0) << "torso tilted more than 10 degrees";

  if (first_fail_t >= 0) return;  // fallen: the contact checks below would only add noise

  // Still standing on both feet, and nothing but the soles touches the floor.
  bool left_contact = false, right_contact = false;
  std::string others;
  for (int c = 0; c < dd->ncon; ++c) {
    const mjContact& con = dd->contact[c];
    if (con.geom1 != floor && con.geom2 != floor) continue;
    const int other = con.geom1 == floor ? con.geom2 : con.geom1;
    left_contact |= other == lsole;
    right_contact |= other == rsole;
    if (other != lsole && other != rsole) {
      const char* name = mj_id2name(m.get(), mjOBJ_GEOM, other);
      others += std::string(" ") + (name ? name : "(unnamed)");
    }
  }
  EXPECT_TRUE(others.empty()) << "geoms other than the soles touch the floor:" << others;
  EXPECT_TRUE(left_contact && right_contact) << "both soles must stay on the floor";
}

}  // namespace

// The C++ joint table (common/include/scenebot/robot/g1.hpp), used where MuJoCo is not linked
// (robot_service), must agree with the MJCF.
TEST(G1Model, CxxJointTableAgreesWithTheModel) {
  namespace g1 = scenebot::robot::g1;
  auto m = Load("g1.xml");
  ASSERT_TRUE(m);
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const auto& spec = g1::kJoints[i];
    const int j = mj_name2id(m.get(), mjOBJ_JOINT, (std::string(spec.name) + "_joint").c_str());
    ASSERT_EQ(j, static_cast<int>(i) + 1) << spec.name;  // after the free joint, in motor order
    EXPECT_NEAR(m->jnt_range[2 * j], spec.lower_rad, 1e-6) << spec.name;
    EXPECT_NEAR(m->jnt_range[2 * j + 1], spec.upper_rad, 1e-6) << spec.name;
    EXPECT_NEAR(m->dof_armature[m->jnt_dofadr[j]], spec.armature_kgm2, 1e-9) << spec.name;
    EXPECT_NEAR(m->actuator_ctrlrange[2 * i + 1], spec.effort_nm, 1e-9) << spec.name;
    EXPECT_EQ(m->actuator_trnid[2 * i], j) << spec.name;
  }
}
