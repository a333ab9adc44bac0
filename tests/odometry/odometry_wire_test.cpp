// scenebot-odometry as a process: its command line (--help, a bad config named by file and line),
// and over loopback DDS between scenebot-sim (the G1 held by the elastic band in the yard of
// walk_sequence.hpp, its head LiDAR and rt/lowstate in real time) and this test, which counts the
// Odometry_ samples it receives and compares them with the sim's ground truth. Not the flat floor:
// a floor alone leaves x, y and yaw to the IMU, and the band's accelerometer is not consistent with
// the motion while the limp robot settles (docs/ODOMETRY.md, "scenebot-sim"). Environment: SCENEBOT_TEST_DOMAIN,
// SCENEBOT_TEST_ODOM_DDS (the odometry's vendor; the sim and this test use Cyclone DDS).
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "../support/process.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"
#include "walk_sequence.hpp"

using namespace std::chrono_literals;
namespace st = scenebot::transport;
using scenebot::testing::Process;

namespace {

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 79;
}
std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : fallback;
}
std::string odometry_exe() { return scenebot::testing::bin_dir() + "/../scenebot-odometry"; }
std::string sim_exe() { return scenebot::testing::bin_dir() + "/../scenebot-sim"; }

TEST(OdometryCli, ShippedConfigsLoad) {
  for (const char* file : {"odometry.yaml", "odometry_sim.yaml"}) {
    Process p({odometry_exe(), "--config", std::string(SCENEBOT_SOURCE_DIR) + "/services/odometry/config/" + file,
               "--domain", "231", "--seconds", "0.5"});
    EXPECT_EQ(p.wait(20s), 0) << file << "\n" << p.output();
    EXPECT_NE(p.output().find("scenebot-odometry: running"), std::string::npos) << p.output();
  }
}

TEST(OdometryCli, HelpListsTheFlags) {
  Process p({odometry_exe(), "--help"});
  ASSERT_EQ(p.wait(20s), 0) << p.output();
  for (const char* flag : {"--dds", "--domain", "--config", "--seconds"}) {
    EXPECT_NE(p.output().find(flag), std::string::npos) << flag << "\n" << p.output();
  }
}

TEST(OdometryCli, BadConfigIsNamedByFileLineAndField) {
  const auto path =
      std::filesystem::temp_directory_path() / ("scenebot_odometry_cli_" + std::to_string(::getpid()) + ".yaml");
  { std::ofstream(path) << "transport:\n  vendor: cyclonedds\nodometry:\n  scan_voxel_m: 0.2\n  map_voxels: 3\n"; }
  Process p({odometry_exe(), "--config", path.string()});
  EXPECT_EQ(p.wait(20s), 2) << p.output();  // every service's exit code for an error
  EXPECT_NE(p.output().find(path.string() + ":5: unknown field 'odometry.map_voxels'"), std::string::npos)
      << p.output();
  std::filesystem::remove(path);
  Process missing({odometry_exe(), "--config", "/nonexistent/odometry.yaml"});
  EXPECT_NE(missing.wait(20s), 0) << missing.output();
}

// What this process saw (written on the vendors' receive threads).
struct Log {
  std::mutex mutex;
  long after_scan = 0, propagated = 0;
  std::optional<scenebot::msg::Odometry> last_scan;
  std::optional<scenebot::msg::GroundTruth> first_truth, last_truth;
  long odometry_active = 0;
  std::vector<int> odometry_states;  // the odometry's lifecycle states, each change once
};

TEST(OdometryWire, TracksTheStandingSimAndCountsItsSamples) {
  const std::string odom_dds = env_or("SCENEBOT_TEST_ODOM_DDS", "cyclonedds");
  const std::string domain = std::to_string(test_domain());
  scenebot::odometry::testing::WalkOptions yard;
  yard.platform_m = 0;
  const std::filesystem::path scene = scenebot::odometry::testing::WalkSequence::write_scene_dir(yard);
  Process sim(
      {sim_exe(), "--scene", scene.string(), "--dds", "cyclonedds", "--domain", domain, "--band", "--seconds", "30"});
  ASSERT_TRUE(sim.wait_for_output("scenebot-sim: running", 20s)) << sim.output();
  std::filesystem::remove_all(scene);  // loaded

  st::TransportConfig config;
  config.vendor = st::Vendor::kCycloneDds;
  config.domain_id = test_domain();
  auto participant = st::Participant::create(config);
  Log log;
  st::Subscriber<scenebot::msg::GroundTruth> truth(*participant, scenebot::topics::kGroundTruth, st::Qos::sensor(),
                                                   [&](const scenebot::msg::GroundTruth& g) {
                                                     std::lock_guard lock(log.mutex);
                                                     if (!log.first_truth) log.first_truth = g;
                                                     log.last_truth = g;
                                                   });
  ASSERT_TRUE(truth.wait_for_publishers(1, 20s)) << sim.output();

  const std::string sim_config = std::string(SCENEBOT_SOURCE_DIR) + "/services/odometry/config/odometry_sim.yaml";
  Process odom({odometry_exe(), "--dds", odom_dds, "--domain", domain, "--config", sim_config, "--seconds", "25"});
  ASSERT_TRUE(odom.wait_for_output("scenebot-odometry: running", 20s)) << odom.output();
  st::Subscriber<scenebot::msg::Odometry> odometry(*participant, scenebot::topics::kOdometry, st::Qos::sensor(),
                                                   [&](const scenebot::msg::Odometry& o) {
                                                     std::lock_guard lock(log.mutex);
                                                     if (o.imu_propagated) {
                                                       ++log.propagated;
                                                     } else {
                                                       ++log.after_scan;
                                                       log.last_scan = o;
                                                     }
                                                   });
  st::Subscriber<scenebot::msg::Health> health(
      *participant, scenebot::topics::kHealth, st::Qos::command(4), [&](const scenebot::msg::Health& h) {
        std::lock_guard lock(log.mutex);
        if (h.service != "odometry") return;
        if (h.state == 2) ++log.odometry_active;
        if (log.odometry_states.empty() || log.odometry_states.back() != h.state) {
          log.odometry_states.push_back(h.state);
        }
      });
  // tracking once the IMU was averaged (0.5 s) and a scan registered; then count 3 s of samples
  ASSERT_TRUE(odom.wait_for_output("scenebot-odometry: tracking", 20s)) << odom.output() << sim.output();
  ASSERT_TRUE(odometry.wait_for_publishers(1, 10s));
  std::this_thread::sleep_for(1s);  // our reader matched: start counting from here
  {
    std::lock_guard lock(log.mutex);
    log.after_scan = 0;
    log.propagated = 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(3s);
  const double window_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::unique_lock lock(log.mutex);
  const long after_scan = log.after_scan, propagated = log.propagated;
  ASSERT_TRUE(log.last_scan && log.first_truth && log.last_truth);
  const auto o = *log.last_scan;
  const auto g0 = *log.first_truth, g = *log.last_truth;
  const long active = log.odometry_active;
  lock.unlock();

  // the odometry's world: on the floor below the start pelvis, x along its start heading
  const Eigen::Quaterniond q0(g0.root_quat_wxyz[0], g0.root_quat_wxyz[1], g0.root_quat_wxyz[2], g0.root_quat_wxyz[3]);
  const Eigen::Matrix3d r0 = q0.toRotationMatrix();
  const double yaw0 = std::atan2(r0(1, 0), r0(0, 0));
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.translate(Eigen::Vector3d(g0.root_pos_w[0], g0.root_pos_w[1], 0));
  world.rotate(Eigen::AngleAxisd(yaw0, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d true_pos = world.inverse() * Eigen::Vector3d(g.root_pos_w[0], g.root_pos_w[1], g.root_pos_w[2]);
  const Eigen::Quaterniond true_q(
      world.linear().transpose() *
      Eigen::Quaterniond(g.root_quat_wxyz[0], g.root_quat_wxyz[1], g.root_quat_wxyz[2], g.root_quat_wxyz[3])
          .toRotationMatrix());
  const Eigen::Vector3d pos(o.position_w[0], o.position_w[1], o.position_w[2]);
  const Eigen::Quaterniond q(o.quat_wxyz[0], o.quat_wxyz[1], o.quat_wxyz[2], o.quat_wxyz[3]);
  const double pos_err = (pos - true_pos).norm();
  const double rot_err = q.angularDistance(true_q);

  odom.kill_now(SIGINT);
  const int odom_rc = odom.wait(15s);
  std::this_thread::sleep_for(300ms);  // the last beat
  std::string states;
  {
    std::lock_guard relock(log.mutex);
    for (int s : log.odometry_states) states += std::to_string(s);
  }
  sim.kill_now(SIGINT);
  sim.wait(15s);
  std::printf(
      "odometry on %s: in %.1f s %ld samples after scans (%.1f Hz), %ld IMU-propagated (%.0f Hz); pelvis at "
      "(%.4f, %.4f, %.4f) m, truth (%.4f, %.4f, %.4f): error %.4f m, %.4f rad; %ld active heartbeats, "
      "lifecycle %s\n",
      odom_dds.c_str(), window_s, after_scan, after_scan / window_s, propagated, propagated / window_s, pos.x(),
      pos.y(), pos.z(), true_pos.x(), true_pos.y(), true_pos.z(), pos_err, rot_err, active, states.c_str());
  EXPECT_EQ(odom_rc, 0) << odom.output();
  // 10 scans/s and 200 LowStates/s of sim time, in real time; best effort on a loaded machine
  EXPECT_GE(after_scan, static_cast<long>(0.7 * 10 * window_s)) << odom.output() << sim.output();
  EXPECT_GE(propagated, static_cast<long>(0.7 * 200 * window_s)) << odom.output();
  EXPECT_LT(pos_err, 0.03) << odom.output();
  EXPECT_LT(rot_err, 0.02) << odom.output();
  EXPECT_GT(active, 0);
  // waiting while it starts (the limp torso settles first), active while tracking, then waiting
  // "stopping" and finalized on exit (transport::Service)
  EXPECT_NE(states.find("1214"), std::string::npos) << states;
  EXPECT_NE(odom.output().find("scenebot-odometry: published "), std::string::npos) << odom.output();
}

}  // namespace
