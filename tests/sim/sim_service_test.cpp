// Tests of the simulated G1: SimRobot in process (real MuJoCo), and the scenebot-sim service as a
// separate process over loopback DDS (real Fast DDS / Cyclone DDS). The cross-process cases read
// SCENEBOT_TEST_DOMAIN, SCENEBOT_TEST_SIM_DDS (the service's vendor) and SCENEBOT_TEST_PEER_DDS (this
// process's vendor) from the environment; CMake registers one ctest entry per vendor pair.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <regex.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

#include "../support/process.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/sim_robot.hpp"
#include "scenebot/sim/stand_controller.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace g1 = scenebot::robot::g1;
namespace st = scenebot::transport;
using scenebot::sim::CommandVerdict;
using scenebot::sim::SimRobot;
using scenebot::sim::SimRobotOptions;
using scenebot::testing::Process;
using unitree_hg::msg::LowCmd;
using unitree_hg::msg::LowState;

namespace {

constexpr std::size_t kLeftElbow = 18;

std::string flat_scene() { return g1::asset_path("g1_flat.xml"); }

SimRobotOptions with_band() {
  SimRobotOptions o;
  o.band.enabled = true;
  return o;
}

// Motor `motor` enabled with the given target and gains, every other motor disabled; sealed.
LowCmd one_motor_cmd(std::size_t motor, float q, float kp, float kd) {
  LowCmd cmd{};
  cmd.mode_machine = g1::kModeMachine29Dof;
  cmd.motor_cmd[motor] = {1, q, 0.0f, 0.0f, kp, kd, 0};
  scenebot::robot::seal(cmd);
  return cmd;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh folder under the temp directory, removed with the object.
class TempDir {
 public:
  TempDir()
      : path_(fs::temp_directory_path() / ("scenebot_sim_test_" + std::to_string(::getpid()) + "_" +
                                           testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

 private:
  fs::path path_;
};

// POSIX extended regex search (std::regex trips GCC 12's maybe-uninitialized under the sanitizers).
bool contains_regex(const std::string& text, const std::string& pattern) {
  regex_t re;
  if (regcomp(&re, pattern.c_str(), REG_EXTENDED | REG_NOSUB) != 0) {
    ADD_FAILURE() << "bad pattern " << pattern;
    return false;
  }
  const bool found = regexec(&re, text.c_str(), 0, nullptr, 0) == 0;
  regfree(&re);
  return found;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// ------------------------------------------------------------------------------------------------
// SimRobot, in process
// ------------------------------------------------------------------------------------------------

// kp 100 / kd 2 on the left elbow towards 1.0 rad with the band on: the joint gets within 0.05 rad
// in well under 1 s of sim time and stays there; every other motor (mode 0) gets exactly zero torque.
TEST(SimRobot, ElbowReachesTargetWhileOtherJointsStayLimp) {
  SimRobot robot(flat_scene(), with_band());
  ASSERT_EQ(robot.apply(one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f)), CommandVerdict::kApplied);
  double reached_s = -1;
  double worst_after = 0;
  double max_other_tau = 0;
  for (int k = 0; k < 200; ++k) {  // 1 s
    robot.step();
    const LowState s = robot.low_state();
    const double err = std::fabs(s.motor_state[kLeftElbow].q - 1.0);
    if (reached_s < 0 && err < 0.05) reached_s = robot.time_s();
    if (reached_s >= 0) worst_after = std::max(worst_after, err);
    for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
      if (i != kLeftElbow) max_other_tau = std::max(max_other_tau, double(std::fabs(s.motor_state[i].tau_est)));
    }
  }
  std::printf("elbow within 0.05 rad of 1.0 after %.3f s sim, worst error after that %.4f rad\n", reached_s,
              worst_after);
  EXPECT_GE(reached_s, 0.0) << "elbow never got within 0.05 rad of 1.0";
  EXPECT_LE(reached_s, 1.0);
  EXPECT_LT(worst_after, 0.05);
  EXPECT_EQ(max_other_tau, 0.0);
  EXPECT_EQ(robot.command_counts().applied, 1u);
}

// Without a command every motor is limp: zero torque everywhere, and without the band the robot falls.
TEST(SimRobot, NoCommandMeansZeroTorqueAndTheRobotFalls) {
  SimRobot robot(flat_scene());
  const double z0 = robot.ground_truth().root_pos_w[2];
  for (int k = 0; k < 200; ++k) {
    robot.step();
    const LowState s = robot.low_state();
    for (std::size_t i = 0; i < g1::kNumJoints; ++i) ASSERT_EQ(s.motor_state[i].tau_est, 0.0f) << "motor " << i;
  }
  const double drop = z0 - robot.ground_truth().root_pos_w[2];
  std::printf("limp, no band: pelvis dropped %.3f m in 1 s\n", drop);
  EXPECT_GT(drop, 0.15);
}

// The MuJoCo stack (g1.xml's nstack; the default for njmax 500 was 1.4 M numbers, 11.5 MB per
// environment, 9 GB for a 1024-environment training run): a limp robot falling and lying on the
// floor, every link in contact (the most constraints any scene of ours gives), uses a small share.
TEST(SimRobot, AFallenRobotUsesAFractionOfTheStack) {
  SimRobot robot(flat_scene());
  for (int k = 0; k < 600; ++k) robot.step();  // 3 s: down and lying
  const mjData* d = robot.data();
  const mjModel* m = robot.model();
  std::printf("lying limp: %d contacts, %d constraint rows, stack %d of %d numbers\n", static_cast<int>(d->maxuse_con),
              static_cast<int>(d->maxuse_efc), static_cast<int>(d->maxuse_stack), static_cast<int>(m->nstack));
  EXPECT_LT(robot.ground_truth().root_pos_w[2], 0.3);  // it did fall
  EXPECT_GE(d->maxuse_con, 4);
  EXPECT_LT(d->maxuse_stack, m->nstack / 10);
  EXPECT_LE(m->nstack, 200000);  // 1.6 MB
}

// A scene too small for its contacts stops with an error naming it, rather than stepping on
// without them (MuJoCo drops every constraint of a step past njmax: the robot would sink).
TEST(SimRobot, RunningOutOfConstraintRowsIsAnError) {
  const fs::path dir = fs::temp_directory_path() / ("scenebot_njmax_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(g1::asset_path("g1.xml"), dir / "g1.xml");  // MuJoCo includes relative to the scene
  {
    std::ofstream out(dir / "scene.xml");
    out << "<mujoco model=\"small\">\n  <include file=\"g1.xml\"/>\n"
        << "  <size njmax=\"20\"/>\n  <worldbody><geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/></worldbody>\n</mujoco>\n";
  }
  SimRobot robot((dir / "scene.xml").string());
  EXPECT_EQ(robot.model()->njmax, 20);
  try {
    for (int k = 0; k < 600; ++k) robot.step();
    ADD_FAILURE() << "a lying robot fit in 20 constraint rows";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("scene.xml: at "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("more than its njmax=20 constraint rows"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// The band holds a limp robot near its start pose; released at 0.5 s, it lets it fall.
TEST(SimRobot, BandHoldsLimpRobotUntilReleased) {
  SimRobotOptions o = with_band();
  o.band.release_after_s = 0.5;
  SimRobot robot(flat_scene(), o);
  const auto gt0 = robot.ground_truth();
  double worst_dz = 0, worst_tilt = 0;
  while (robot.time_s() < 0.5 - 1e-9) {
    robot.step();
    const auto gt = robot.ground_truth();
    worst_dz = std::max(worst_dz, std::fabs(gt.root_pos_w[2] - gt0.root_pos_w[2]));
    worst_tilt = std::max(worst_tilt, 2 * std::acos(std::min(1.0, std::fabs(gt.root_quat_wxyz[0]))));
  }
  EXPECT_TRUE(robot.band_engaged());
  std::printf("band on, limp: pelvis height within %.1f mm, tilt within %.3f rad\n", worst_dz * 1000, worst_tilt);
  EXPECT_LT(worst_dz, 0.02);
  EXPECT_LT(worst_tilt, 0.05);
  robot.step();
  EXPECT_FALSE(robot.band_engaged());
  for (int k = 0; k < 200; ++k) robot.step();
  EXPECT_LT(robot.ground_truth().root_pos_w[2], gt0.root_pos_w[2] - 0.15) << "released robot did not fall";
  EXPECT_EQ(robot.model()->dof_damping[0], 0.0) << "band damping not removed on release";
}

// The driver clamps the PD torque to the motor's effort limit (25 N m for the elbow), every step.
TEST(SimRobot, TorqueIsClampedToTheEffortLimit) {
  SimRobot robot(flat_scene(), with_band());
  ASSERT_EQ(robot.apply(one_motor_cmd(kLeftElbow, 2.0f, 10000.0f, 0.0f)), CommandVerdict::kApplied);
  robot.step();
  EXPECT_EQ(robot.low_state().motor_state[kLeftElbow].tau_est, static_cast<float>(g1::kJoints[kLeftElbow].effort_nm));
  ASSERT_EQ(robot.apply(one_motor_cmd(kLeftElbow, -1.0f, 10000.0f, 0.0f)), CommandVerdict::kApplied);
  robot.step();
  EXPECT_EQ(robot.low_state().motor_state[kLeftElbow].tau_est, -static_cast<float>(g1::kJoints[kLeftElbow].effort_nm));
}

// A command changed after sealing is dropped and counted; the previous good command stays in force.
TEST(SimRobot, BadCrcIsDroppedAndTheLastGoodCommandStays) {
  SimRobot robot(flat_scene(), with_band());
  ASSERT_EQ(robot.apply(one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f)), CommandVerdict::kApplied);
  for (int k = 0; k < 100; ++k) robot.step();
  LowCmd bad = one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f);
  bad.motor_cmd[kLeftElbow].q = -0.5f;  // after sealing
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(robot.apply(bad), CommandVerdict::kBadCrc);
    robot.step();
  }
  EXPECT_NEAR(robot.low_state().motor_state[kLeftElbow].q, 1.0, 0.05);
  const auto& c = robot.command_counts();
  EXPECT_EQ(c.received, 101u);
  EXPECT_EQ(c.applied, 1u);
  EXPECT_EQ(c.bad_crc, 100u);
  EXPECT_EQ(c.bad_value, 0u);
}

// A non-finite value (even sealed, even on a disabled motor) or a negative gain is dropped: no NaN
// ever reaches the physics.
TEST(SimRobot, NonFiniteValuesAndNegativeGainsAreDropped) {
  SimRobot robot(flat_scene(), with_band());
  ASSERT_EQ(robot.apply(one_motor_cmd(kLeftElbow, 0.5f, 100.0f, 2.0f)), CommandVerdict::kApplied);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int field = 0; field < 5; ++field) {
    LowCmd c = one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f);
    auto& m = c.motor_cmd[field == 4 ? 3 : kLeftElbow];  // field 4: the NaN is on disabled motor 3
    float* values[5] = {&m.q, &m.dq, &m.tau, &m.kp, &m.kd};
    *values[field] = field % 2 == 0 ? nan : inf;
    scenebot::robot::seal(c);
    EXPECT_EQ(robot.apply(c), CommandVerdict::kBadValue) << "field " << field;
  }
  LowCmd negative = one_motor_cmd(kLeftElbow, 1.0f, -100.0f, 2.0f);
  EXPECT_EQ(robot.apply(negative), CommandVerdict::kBadValue);
  for (int k = 0; k < 100; ++k) robot.step();
  const LowState s = robot.low_state();
  EXPECT_TRUE(std::isfinite(s.motor_state[kLeftElbow].tau_est));
  EXPECT_NEAR(s.motor_state[kLeftElbow].q, 0.5, 0.05);  // the first (good) command still drives it
  EXPECT_EQ(robot.command_counts().bad_value, 6u);
}

// LowState: sealed (CRC ok), 29-DoF mode, tick = sim time in ms, q/dq of the model's joints.
TEST(SimRobot, LowStateIsSealedWithTickInMilliseconds) {
  SimRobot robot(flat_scene(), with_band());
  EXPECT_TRUE(scenebot::robot::crc_ok(robot.low_state()));
  for (int k = 1; k <= 7; ++k) {
    robot.step();
    const LowState s = robot.low_state();
    ASSERT_TRUE(scenebot::robot::crc_ok(s));
    EXPECT_EQ(s.tick, static_cast<std::uint32_t>(5 * k));
    EXPECT_EQ(s.mode_machine, g1::kModeMachine29Dof);
    EXPECT_FLOAT_EQ(s.motor_state[3].q, static_cast<float>(robot.data()->qpos[7 + 3]));
    EXPECT_FLOAT_EQ(s.motor_state[3].dq, static_cast<float>(robot.data()->qvel[6 + 3]));
  }
}

// Driven through LowCmd like robot_service drives the robot (stand targets and hold gains, one command
// per physics step, no band), the G1 stands: both feet on the terrain carrying its weight, the pelvis
// IMU reading gravity as specific force (+9.81 m/s^2 up) and an upright attitude.
TEST(SimRobot, StandsUnderLowCmdAndReportsContactsAndImu) {
  SimRobot robot(flat_scene());
  const scenebot::sim::StandController stand(robot.model());
  const double z0 = robot.ground_truth().root_pos_w[2];
  double mass = 0;
  for (int b = 1; b < robot.model()->nbody; ++b) mass += robot.model()->body_mass[b];
  for (int k = 0; k < 400; ++k) {  // 2 s
    const auto q_star = stand.targets(robot.model(), robot.mutable_data());
    LowCmd cmd{};
    cmd.mode_machine = g1::kModeMachine29Dof;
    for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
      cmd.motor_cmd[i] = {1,
                          static_cast<float>(q_star[i]),
                          0.0f,
                          0.0f,
                          static_cast<float>(g1::kJoints[i].hold_kp),
                          static_cast<float>(g1::kJoints[i].hold_kd),
                          0};
    }
    scenebot::robot::seal(cmd);
    ASSERT_EQ(robot.apply(cmd), CommandVerdict::kApplied);
    robot.step();
  }
  const auto gt = robot.ground_truth();
  const auto imu = robot.low_state().imu_state;
  const double feet_n = gt.contact_force_n[4] + gt.contact_force_n[6];
  std::printf("standing 2 s: pelvis dz %.1f mm, feet carry %.1f N of m g = %.1f N, acc z %.2f m/s^2, rpy %.3f %.3f\n",
              (gt.root_pos_w[2] - z0) * 1000, feet_n, mass * 9.81, imu.accelerometer[2], imu.rpy[0], imu.rpy[1]);
  EXPECT_NEAR(gt.root_pos_w[2], z0, 0.03);
  EXPECT_EQ(gt.contacts[4], 1) << "left foot on terrain";
  EXPECT_EQ(gt.contacts[6], 1) << "right foot on terrain";
  EXPECT_EQ(gt.contacts[0] + gt.contacts[2] + gt.contacts[8], 0) << "wrists or pelvis touching terrain";
  EXPECT_NEAR(feet_n, mass * 9.81, 0.1 * mass * 9.81);
  EXPECT_NEAR(imu.accelerometer[2], 9.81, 0.5);
  EXPECT_NEAR(imu.quaternion[0], 1.0, 0.01);
  EXPECT_LT(std::fabs(imu.rpy[0]) + std::fabs(imu.rpy[1]), 0.1);
  EXPECT_NEAR(robot.torso_imu().accelerometer[2], 9.81, 1.0);
  EXPECT_EQ(gt.stamp_ns, 2'000'000'000u);
}

TEST(SimRobot, MissingSceneErrorNamesThePath) {
  const std::string path = "/nonexistent/scenebot/scene_that_is_not_there.xml";
  try {
    SimRobot robot(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(SimRobot, SceneFolderWithoutSceneXmlIsRefused) {
  TempDir dir;
  EXPECT_THROW(
      {
        try {
          SimRobot robot(dir.path().string());
        } catch (const std::runtime_error& e) {
          EXPECT_TRUE(contains_regex(e.what(), dir.path().string() + ".*scene.xml")) << e.what();
          throw;
        }
      },
      std::runtime_error);
}

// A scene folder: scene.xml (here a copy of g1_flat.xml next to a copy of g1.xml) loads.
TEST(SimRobot, SceneFolderLoadsItsSceneXml) {
  TempDir dir;
  dir.write("g1.xml", read_text(g1::asset_path("g1.xml")));
  const std::string scene = dir.write("scene.xml", read_text(flat_scene()));
  SimRobot robot(dir.path().string());
  EXPECT_EQ(robot.scene_path(), scene);
  EXPECT_EQ(robot.model()->nu, static_cast<int>(g1::kNumJoints));
}

TEST(SimRobot, BrokenXmlErrorNamesTheFile) {
  TempDir dir;
  const std::string path = dir.write("broken.xml", "<mujoco><worldbody><body name='a'></worldbody>");
  try {
    SimRobot robot(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

// Models that are not our G1 are refused, naming the file and the first thing that is wrong.
TEST(SimRobot, ModelsWithWrongJointsAreRejected) {
  TempDir dir;
  // a joint renamed: the 19th hinge (motor 18) is not left_elbow_joint
  dir.write("g1.xml", replace_all(read_text(g1::asset_path("g1.xml")), "\"left_elbow_joint\"", "\"elbow_l_joint\""));
  const std::string renamed = dir.write("renamed.xml", read_text(flat_scene()));
  // two joints swapped in order: the hinges are not in motor order
  const std::string swapped_text =
      replace_all(replace_all(replace_all(read_text(g1::asset_path("g1.xml")), "\"left_wrist_pitch_joint\"", "\"@@\""),
                              "\"left_wrist_yaw_joint\"", "\"left_wrist_pitch_joint\""),
                  "\"@@\"", "\"left_wrist_yaw_joint\"");
  const std::string swapped = dir.write("swapped.xml", swapped_text);
  // too few joints
  const std::string small = dir.write("small.xml", R"(<mujoco>
  <worldbody><body name="pelvis"><freejoint/><geom size="0.1"/>
    <body><joint name="left_hip_pitch_joint"/><geom size="0.05"/></body></body></worldbody>
</mujoco>)");
  const std::pair<std::string, std::string> cases[] = {
      {renamed, "joint 19 is 'elbow_l_joint', expected the hinge 'left_elbow_joint' \\(motor 18\\)"},
      {swapped, "joint 21 is 'left_wrist_yaw_joint', expected the hinge 'left_wrist_pitch_joint' \\(motor 20\\)"},
      {small, "2 joints, expected a free joint and 29 hinges"},
  };
  for (const auto& [path, why] : cases) {
    try {
      SimRobot robot(path);
      ADD_FAILURE() << path << ": accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_TRUE(contains_regex(e.what(), path + ": not the SceneBot G1.*" + why)) << e.what();
    }
  }
}

TEST(SimRobot, SceneWithAnotherTimestepIsRefused) {
  TempDir dir;
  dir.write("g1.xml", replace_all(read_text(g1::asset_path("g1.xml")), "timestep=\"0.005\"", "timestep=\"0.002\""));
  const std::string path = dir.write("fast.xml", read_text(flat_scene()));
  try {
    SimRobot robot(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains_regex(e.what(), path + ": .*timestep 0.002")) << e.what();
  }
}

// ------------------------------------------------------------------------------------------------
// scenebot-sim over loopback DDS, a separate process
// ------------------------------------------------------------------------------------------------

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 78;
}
std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : fallback;
}
std::string sim_exe() { return scenebot::testing::bin_dir() + "/../scenebot-sim"; }

std::unique_ptr<st::Participant> peer_participant() {
  st::TransportConfig config;
  config.vendor = st::parse_vendor(env_or("SCENEBOT_TEST_PEER_DDS", "fastdds"));
  config.domain_id = test_domain();
  return st::Participant::create(config);
}

// The sim's exit line "lowcmd received N, applied A, bad crc M, bad value K".
struct SimCounts {
  long received = -1, applied = -1, bad_crc = -1, bad_value = -1, steps = -1;
};
SimCounts parse_counts(const std::string& out) {
  SimCounts c;
  if (const auto at = out.find("lowcmd received "); at != std::string::npos) {
    std::sscanf(out.c_str() + at, "lowcmd received %ld, applied %ld, bad crc %ld, bad value %ld", &c.received,
                &c.applied, &c.bad_crc, &c.bad_value);
  }
  for (std::size_t at = out.find("scenebot-sim: "); at != std::string::npos; at = out.find("scenebot-sim: ", at + 1)) {
    if (std::sscanf(out.c_str() + at, "scenebot-sim: %ld steps", &c.steps) == 1) break;
  }
  return c;
}

// What this process saw of rt/lowstate (written on the vendor's receive thread).
struct LowStateLog {
  std::mutex mutex;
  long received = 0;
  long crc_ok = 0;
  float elbow_q = std::numeric_limits<float>::quiet_NaN();
  float elbow_min = std::numeric_limits<float>::infinity();
  float elbow_max = -std::numeric_limits<float>::infinity();
  std::uint32_t tick = 0;
  long ticks_not_multiple_of_5 = 0;

  void on(const LowState& s) {
    std::lock_guard lock(mutex);
    ++received;
    if (scenebot::robot::crc_ok(s)) ++crc_ok;
    elbow_q = s.motor_state[kLeftElbow].q;
    elbow_min = std::min(elbow_min, elbow_q);
    elbow_max = std::max(elbow_max, elbow_q);
    tick = s.tick;
    if (s.tick % 5 != 0) ++ticks_not_multiple_of_5;
  }
  void reset_range() {
    std::lock_guard lock(mutex);
    elbow_min = std::numeric_limits<float>::infinity();
    elbow_max = -std::numeric_limits<float>::infinity();
  }
  template <class F>
  auto read(F f) {
    std::lock_guard lock(mutex);
    return f(*this);
  }
};

// Publishes `cmd` at 500 Hz until `done()` or the timeout; returns whether done() became true.
template <class Done>
bool publish_at_500hz(st::Publisher<LowCmd>& pub, const LowCmd& cmd, std::chrono::milliseconds timeout, Done done,
                      long* sent = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  while (std::chrono::steady_clock::now() - t0 < timeout) {
    pub.publish(cmd);
    if (sent != nullptr) ++*sent;
    if (done()) return true;
    next += 2ms;
    std::this_thread::sleep_until(next);
  }
  return done();
}

// The service in real time, commanded over DDS by this process (the other vendor): the elbow reaches
// the commanded 1.0 rad, every LowState arrives sealed, and commands with a bad CRC (asking for
// -0.5 rad) are dropped and counted while the last good one holds the joint.
TEST(SimServiceWire, TracksCommandAndDropsBadCrc) {
  const std::string sim_dds = env_or("SCENEBOT_TEST_SIM_DDS", "cyclonedds");
  Process sim({sim_exe(), "--dds", sim_dds, "--domain", std::to_string(test_domain()), "--band", "--seconds", "60"});
  ASSERT_TRUE(sim.wait_for_output("scenebot-sim: running", 20s)) << sim.output();

  auto participant = peer_participant();
  st::Publisher<LowCmd> commands(*participant, scenebot::topics::kLowCmd, st::Qos::sensor());
  LowStateLog log;
  st::Subscriber<LowState> states(*participant, scenebot::topics::kLowState, st::Qos::sensor(),
                                  [&log](const LowState& s) { log.on(s); });
  const LowCmd good = one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f);

  // matched both ways: a LowState proves sim -> us; the joint moving proves us -> sim
  ASSERT_TRUE(publish_at_500hz(commands, good, 20s, [&] { return log.read([](auto& l) { return l.received > 0; }); }))
      << "no LowState within 20 s\n"
      << sim.output();
  const auto first_state = std::chrono::steady_clock::now();
  const bool reached = publish_at_500hz(
      commands, good, 10s, [&] { return log.read([](auto& l) { return std::fabs(l.elbow_q - 1.0f) < 0.05f; }); });
  const double reach_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - first_state).count();
  ASSERT_TRUE(reached) << "elbow at " << log.read([](auto& l) { return l.elbow_q; }) << "\n" << sim.output();
  // settle 0.3 s, then hold for 1 s: it stays there
  publish_at_500hz(commands, good, 300ms, [] { return false; });
  log.reset_range();
  const long before_hold = log.read([](auto& l) { return l.received; });
  publish_at_500hz(commands, good, 1000ms, [] { return false; });
  const auto [received, crc_ok, hold_min, hold_max] =
      log.read([](auto& l) { return std::tuple(l.received, l.crc_ok, l.elbow_min, l.elbow_max); });
  const double hold_rate_hz = static_cast<double>(received - before_hold) / 1.0;

  // bad CRC, asking for -0.5 rad: dropped, the joint stays at 1.0
  LowCmd bad = good;
  bad.motor_cmd[kLeftElbow].q = -0.5f;  // after sealing
  ASSERT_FALSE(scenebot::robot::crc_ok(bad));
  log.reset_range();
  long bad_sent = 0;
  publish_at_500hz(
      commands, bad, 1000ms, [] { return false; }, &bad_sent);
  const auto [received_end, crc_ok_end, bad_min, bad_max] =
      log.read([](auto& l) { return std::tuple(l.received, l.crc_ok, l.elbow_min, l.elbow_max); });

  sim.kill_now(SIGINT);
  const int rc = sim.wait(15s);
  const SimCounts c = parse_counts(sim.output());
  std::printf(
      "sim %s, test %s: elbow within 0.05 of 1.0 %.2f s after the first LowState; hold [%.4f, %.4f]; "
      "LowStates %ld, CRC ok %ld (%.0f Hz while holding); bad-CRC phase: sent %ld, elbow [%.4f, %.4f]; sim: "
      "lowcmd received %ld, applied %ld, bad crc %ld\n",
      sim_dds.c_str(), env_or("SCENEBOT_TEST_PEER_DDS", "fastdds").c_str(), reach_s, hold_min, hold_max, received_end,
      crc_ok_end, hold_rate_hz, bad_sent, bad_min, bad_max, c.received, c.applied, c.bad_crc);
  SCOPED_TRACE("sim output:\n" + sim.output());
  EXPECT_EQ(rc, 0);
  EXPECT_LT(reach_s, 5.0);
  EXPECT_GT(hold_min, 0.95f);
  EXPECT_LT(hold_max, 1.05f);
  EXPECT_GE(received, 100);
  EXPECT_EQ(crc_ok, received);
  EXPECT_EQ(crc_ok_end, received_end);
  EXPECT_GT(hold_rate_hz, 100.0);  // 200 Hz nominal; loose for a loaded 2-core machine
  EXPECT_GT(received_end - received, 50) << "LowStates stopped during the bad-CRC phase";
  EXPECT_GT(bad_min, 0.95f) << "the joint moved towards the bad command's -0.5 rad";
  EXPECT_LT(bad_max, 1.05f);
  EXPECT_GT(c.bad_crc, 0);
  EXPECT_LE(c.bad_crc, bad_sent);
  EXPECT_GT(c.applied, 0);
  EXPECT_EQ(c.bad_value, 0);
  EXPECT_EQ(c.received, c.applied + c.bad_crc);
}

// Lock-step: each LowCmd advances exactly one 0.005 s step, so the LowState tick after the k-th
// command is 5 k ms, however fast or slow the commands come.
TEST(SimServiceWire, LockstepAdvancesOneStepPerCommand) {
  const std::string sim_dds = env_or("SCENEBOT_TEST_SIM_DDS", "cyclonedds");
  Process sim({sim_exe(), "--dds", sim_dds, "--domain", std::to_string(test_domain()), "--band", "--lockstep",
               "--seconds", "60"});
  ASSERT_TRUE(sim.wait_for_output("scenebot-sim: running", 20s)) << sim.output();
  auto participant = peer_participant();
  st::Publisher<LowCmd> commands(*participant, scenebot::topics::kLowCmd, st::Qos::sensor());
  LowStateLog log;
  st::Subscriber<LowState> states(*participant, scenebot::topics::kLowState, st::Qos::sensor(),
                                  [&log](const LowState& s) { log.on(s); });
  auto tick = [&] { return log.read([](auto& l) { return l.received > 0 ? static_cast<long>(l.tick) : -1L; }); };
  // while idle the sim re-sends its current state every 50 ms
  ASSERT_TRUE(st::detail::wait_until([&] { return tick() == 0; }, 20s)) << "no start state\n" << sim.output();

  const LowCmd good = one_motor_cmd(kLeftElbow, 1.0f, 100.0f, 2.0f);
  constexpr long kSteps = 200;  // 1 s of sim time
  long resends = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 1; k <= kSteps; ++k) {
    commands.publish(good);
    // a lost command (best effort) shows as the old tick re-sent: send it again
    while (!st::detail::wait_until([&] { return tick() >= 5 * k; }, 200ms)) {
      ASSERT_EQ(tick(), 5 * (k - 1)) << "step " << k << "\n" << sim.output();
      ASSERT_LT(++resends, 50) << sim.output();
      commands.publish(good);
    }
    ASSERT_EQ(tick(), 5 * k) << "one command advanced more than one step";
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const float elbow = log.read([](auto& l) { return l.elbow_q; });
  sim.kill_now(SIGINT);
  const int rc = sim.wait(15s);
  const SimCounts c = parse_counts(sim.output());
  std::printf("lock-step, sim %s: %ld steps in %.2f s wall (%.0f steps/s), %ld resends, elbow %.4f after 1 s sim\n",
              sim_dds.c_str(), kSteps, wall_s, kSteps / wall_s, resends, elbow);
  SCOPED_TRACE("sim output:\n" + sim.output());
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(c.steps, c.received);
  EXPECT_EQ(c.steps, kSteps);
  EXPECT_NEAR(elbow, 1.0f, 0.05f);
  EXPECT_EQ(log.read([](auto& l) { return l.ticks_not_multiple_of_5; }), 0);
}

}  // namespace

// The head LiDAR over DDS: a scan every 0.1 s of sim time, ~20,000 rays of which the floor returns
// the downward share, points in the sensor frame (the floor ~1.24 m below the head), time offsets
// inside the scan period, and no return from the robot itself.
TEST(SimServiceWire, LidarScansArriveAtTenHz) {
  const std::string sim_dds = env_or("SCENEBOT_TEST_SIM_DDS", "cyclonedds");
  Process sim({sim_exe(), "--dds", sim_dds, "--domain", std::to_string(test_domain()), "--band", "--seconds", "6"});
  ASSERT_TRUE(sim.wait_for_output("scenebot-sim: running", 20s)) << sim.output();
  auto peer = peer_participant();
  std::mutex mutex;
  std::vector<scenebot::msg::PointCloud> clouds;
  st::Subscriber<scenebot::msg::PointCloud> sub(*peer, scenebot::topics::kLidar, st::Qos::sensor(),
                                                [&](const scenebot::msg::PointCloud& c) {
                                                  std::lock_guard lock(mutex);
                                                  clouds.push_back(c);
                                                });
  ASSERT_TRUE(sub.wait_for_publishers(1, 10s));
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(2s);
  std::lock_guard lock(mutex);
  const double window_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_GE(clouds.size(), 10u) << sim.output();
  const auto& last = clouds.back();
  std::printf("lidar: %zu scans in %.1f s, last scan %zu points, seq %llu\n", clouds.size(), window_s,
              last.points.size(), static_cast<unsigned long long>(last.seq));
  EXPECT_GT(static_cast<double>(clouds.size()) / window_s, 7.0);  // 10 Hz of sim time in real time
  EXPECT_GT(last.points.size(), 5000u);
  EXPECT_LT(last.points.size(), 20001u);
  // Only the floor is in this scene and the robot is excluded, so whatever pose the limp robot's
  // head has, every return lies on one plane (a least-squares fit) at the head's height above it.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : last.points) {
    ASSERT_GE(p.offset_time_s, 0.0f);
    ASSERT_LT(p.offset_time_s, 0.1f);
    const double range = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    ASSERT_GT(range, 0.1);
    ASSERT_LT(range, 40.0);
    mean += Eigen::Vector3d(p.x, p.y, p.z);
  }
  mean /= static_cast<double>(last.points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : last.points) {
    const Eigen::Vector3d d = Eigen::Vector3d(p.x, p.y, p.z) - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);  // smallest spread: the plane's normal
  const double height = std::abs(normal.dot(mean));         // the sensor's distance to that plane
  double rms = 0;
  for (const auto& p : last.points) rms += std::pow(normal.dot(Eigen::Vector3d(p.x, p.y, p.z) - mean), 2);
  rms = std::sqrt(rms / static_cast<double>(last.points.size()));
  std::printf("lidar: returns on one plane within %.2f mm rms, %.3f m below the sensor\n", rms * 1000, height);
  EXPECT_LT(rms, 0.005);  // float32 points over up to 40 m
  EXPECT_GT(height, 0.3);
  EXPECT_LT(height, 1.6);
  for (std::size_t i = 1; i < clouds.size(); ++i) {
    EXPECT_EQ(clouds[i].stamp_ns - clouds[i - 1].stamp_ns, 100'000'000ull * (clouds[i].seq - clouds[i - 1].seq));
  }
}

// IMU errors: a fixed bias within its range and white noise of the given deviation.
TEST(SimRobot, ImuNoiseHasItsBiasAndDeviation) {
  scenebot::sim::SimRobot truth(scenebot::robot::g1::asset_path("g1_flat.xml"));
  scenebot::sim::SimRobotOptions options;
  options.imu = scenebot::sim::ImuNoise::typical();
  scenebot::sim::SimRobot noisy(scenebot::robot::g1::asset_path("g1_flat.xml"), options);
  const auto exact = truth.low_state().imu_state;
  EXPECT_EQ(truth.low_state().imu_state.gyroscope, exact.gyroscope);  // no noise: the same every read
  constexpr int kN = 4000;
  std::array<double, 3> mean{}, var{};
  std::vector<std::array<float, 3>> samples;
  for (int i = 0; i < kN; ++i) samples.push_back(noisy.low_state().imu_state.gyroscope);  // same state, new noise
  for (const auto& s : samples) {
    for (int k = 0; k < 3; ++k) mean[k] += (s[k] - exact.gyroscope[k]) / kN;
  }
  for (const auto& s : samples) {
    for (int k = 0; k < 3; ++k) var[k] += std::pow(s[k] - exact.gyroscope[k] - mean[k], 2) / (kN - 1);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(std::abs(mean[k]), 0.005 + 4 * 0.0035 / std::sqrt(double(kN))) << "axis " << k;  // the bias
    EXPECT_NEAR(std::sqrt(var[k]), 0.0035, 0.0035 * 0.1) << "axis " << k;                      // the noise
  }
}
