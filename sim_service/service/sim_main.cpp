// scenebot-sim: the simulated G1 on the robot's own wire (docs/SIM_SERVICE.md). Publishes rt/lowstate
// (sealed, pelvis IMU), rt/secondary_imu (torso IMU), rt/scenebot/ground_truth and a heartbeat on
// rt/scenebot/health; subscribes rt/lowcmd, drops and counts commands with a bad CRC or a non-finite
// value, and drives each motor with tau + kp (q* - q) + kd (dq* - dq) at every physics step.
//
// The head LiDAR (rt/scenebot/lidar, a Livox MID-360-like scan every 0.1 s of sim time, points in
// the sensor frame with their time offsets) comes from our ray caster; the robot is not in it.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/lidar.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/ray_caster.hpp"
#include "scenebot/sim/sim_robot.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
using scenebot::sim::SimRobot;
using Clock = std::chrono::steady_clock;
using unitree_hg::msg::LowCmd;

volatile std::sig_atomic_t g_release_band = 0;
extern "C" void on_release(int) { g_release_band = 1; }

constexpr int kPhysicsHz = 200;  // 1 / SimRobot::kTimestep_s
constexpr auto kStepPeriod = std::chrono::microseconds(5000);
constexpr auto kHealthPeriod = std::chrono::milliseconds(100);
// lock-step: re-send the current state when no command came for this long (a lost best-effort
// sample must not stall a controller that waits for the state before commanding)
constexpr auto kLockstepResend = std::chrono::milliseconds(50);
// real time: a loop this far behind its schedule restarts it instead of bursting to catch up
constexpr auto kMaxLag = std::chrono::milliseconds(100);

struct Options {
  st::ServiceFlags service;
  std::string scene = scenebot::robot::g1::asset_path("g1_flat.xml");
  int rate_hz = kPhysicsHz;
  bool lockstep = false;
  bool band = false;
  double band_release_s = 0;
  double seconds = 0;
  bool lidar = true;
  bool imu_noise = false;
  std::vector<double> start_pose;  // x, y, yaw; empty: the scene's own start
};

// Commands received on the vendor's thread, consumed one physics step each (lock-step mode). Bounded:
// a sender far ahead of the physics loses its oldest commands (counted), never the process's memory.
class CommandQueue {
 public:
  static constexpr std::size_t kCapacity = 1024;
  void push(const LowCmd& cmd) {
    {
      std::lock_guard lock(mutex_);
      if (queue_.size() >= kCapacity) {
        queue_.pop_front();
        ++overflowed_;
      }
      queue_.push_back(cmd);
    }
    ready_.notify_one();
  }
  std::optional<LowCmd> pop(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [&] { return !queue_.empty(); })) return std::nullopt;
    LowCmd cmd = queue_.front();
    queue_.pop_front();
    return cmd;
  }
  std::uint64_t overflowed() {
    std::lock_guard lock(mutex_);
    return overflowed_;
  }

 private:
  std::uint64_t overflowed_ = 0;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<LowCmd> queue_;
};

int run(const Options& o) {
  scenebot::sim::SimRobotOptions sim_options;
  sim_options.band.enabled = o.band;
  sim_options.band.release_after_s = o.band_release_s;
  if (o.imu_noise) sim_options.imu = scenebot::sim::ImuNoise::typical();
  if (!o.start_pose.empty()) sim_options.start_pose = {o.start_pose[0], o.start_pose[1], o.start_pose[2]};
  std::optional<SimRobot> loaded;
  st::Service service(
      "sim", o.service, [&] { loaded.emplace(o.scene, sim_options); }, kHealthPeriod);
  SimRobot& robot = *loaded;
  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  st::Publisher<unitree_hg::msg::LowState> low_state(participant, scenebot::topics::kLowState, st::Qos::sensor());
  st::Publisher<unitree_hg::msg::IMUState> torso_imu(participant, scenebot::topics::kSecondaryImu, st::Qos::sensor());
  st::Publisher<scenebot::msg::GroundTruth> ground_truth(participant, scenebot::topics::kGroundTruth,
                                                         st::Qos::sensor());
  st::Publisher<scenebot::msg::PointCloud> lidar(participant, scenebot::topics::kLidar, st::Qos::large_sensor());
  const int lidar_site = o.lidar ? scenebot::sim::require_id(robot.model(), mjOBJ_SITE, "lidar") : -1;
  std::optional<scenebot::sim::RayCaster> caster;
  if (o.lidar) caster.emplace(robot.model(), scenebot::sim::require_id(robot.model(), mjOBJ_BODY, "pelvis"));
  const scenebot::sim::LivoxPattern pattern;
  const int lidar_every = static_cast<int>(std::lround(pattern.config().period_s / SimRobot::kTimestep_s));
  scenebot::msg::PointCloud cloud;
  cloud.frame_id = "lidar";
  // real time polls the newest commands once per step; lock-step takes every command as it arrives
  CommandQueue queue;
  std::optional<st::Subscriber<LowCmd>> low_cmd;
  if (o.lockstep) {
    low_cmd.emplace(participant, scenebot::topics::kLowCmd, st::Qos::sensor(),
                    [&queue](const LowCmd& c) { queue.push(c); });
  } else {
    low_cmd.emplace(participant, scenebot::topics::kLowCmd, st::Qos::sensor());
  }

  // lock-step answers every command with the state it produced, whatever --rate-hz says
  const int publish_every = o.lockstep ? 1 : kPhysicsHz / o.rate_hz;
  std::printf("scenebot-sim: scene %s\n", robot.scene_path().c_str());
  std::printf("scenebot-sim: dds %s, domain %d, %s, lowstate every %d physics step(s) (%d Hz of sim time), band %s",
              std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id,
              o.lockstep ? "lock-step (one 0.005 s step per LowCmd)" : "real time", publish_every,
              kPhysicsHz / publish_every, o.band ? "on" : "off");
  if (o.band && o.band_release_s > 0) std::printf(" (released at %.2f s)", o.band_release_s);
  std::printf("\nscenebot-sim: running");
  if (o.seconds > 0) std::printf(" for %g s", o.seconds);
  std::printf("\n");
  std::fflush(stdout);

  auto send_health = [&] {
    const auto& c = robot.command_counts();
    char detail[160];
    std::snprintf(detail, sizeof detail, "t %.3f s, lowcmd %llu, bad crc %llu, bad value %llu, band %s", robot.time_s(),
                  static_cast<unsigned long long>(c.received), static_cast<unsigned long long>(c.bad_crc),
                  static_cast<unsigned long long>(c.bad_value), robot.band_engaged() ? "on" : "off");
    service.beat(st::Lifecycle::kActive, detail);
  };

  std::uint64_t steps = 0, overruns = 0;
  bool band_was_engaged = robot.band_engaged();
  auto publish_state = [&] {
    low_state.publish(robot.low_state());
    torso_imu.publish(robot.torso_imu());
  };
  auto advance = [&] {
    if (g_release_band != 0) robot.release_band();
    robot.step();
    ++steps;
    if (steps % static_cast<std::uint64_t>(publish_every) == 0) publish_state();
    ground_truth.publish(robot.ground_truth());  // 200 Hz, DESIGN.md
    // sensors at their own rates: a LiDAR scan every 0.1 s of sim time
    if (caster && steps % static_cast<std::uint64_t>(lidar_every) == 0) {
      const mjData* d = robot.data();
      caster->update(d);
      const auto points =
          pattern.scan(*caster, d->site_xpos + 3 * lidar_site, d->site_xmat + 9 * lidar_site, robot.time_s());
      cloud.stamp_ns = static_cast<std::uint64_t>(std::llround(robot.time_s() * 1e9));
      ++cloud.seq;
      cloud.points.resize(points.size());
      for (std::size_t i = 0; i < points.size(); ++i) {
        cloud.points[i] = {points[i].x, points[i].y, points[i].z, points[i].intensity, points[i].offset_time_s};
      }
      lidar.publish(cloud);
    }
    if (band_was_engaged && !robot.band_engaged()) {
      std::printf("scenebot-sim: elastic band released at %.3f s\n", robot.time_s());
      std::fflush(stdout);
    }
    band_was_engaged = robot.band_engaged();
  };

  const auto wall0 = Clock::now();
  const auto end = o.seconds > 0
                       ? wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds))
                       : Clock::time_point::max();
  auto next_health = wall0;
  auto next_step = wall0;
  auto last_activity = wall0;
  publish_state();  // the start state, so a controller that waits for a LowState can begin
  while (!st::Service::stop_requested() && Clock::now() < end) {
    if (o.lockstep) {
      if (auto cmd = queue.pop(std::chrono::milliseconds(10))) {
        robot.apply(*cmd);
        advance();
        last_activity = Clock::now();
      } else if (Clock::now() - last_activity > kLockstepResend) {
        publish_state();
        last_activity = Clock::now();
      }
    } else {
      for (const auto& cmd : low_cmd->take_all()) robot.apply(cmd);  // the last good one stays in force
      advance();
      next_step += kStepPeriod;
      const auto now = Clock::now();
      if (now > next_step + kMaxLag) {
        ++overruns;
        next_step = now;
      }
      std::this_thread::sleep_until(next_step);
    }
    if (Clock::now() >= next_health) {
      send_health();
      next_health += kHealthPeriod;
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  const auto& c = robot.command_counts();
  std::printf(
      "scenebot-sim: %llu steps, %.3f s simulated in %.3f s wall, lowstate published %llu (%.1f Hz), "
      "real-time overruns %llu, instability resets %d\n",
      static_cast<unsigned long long>(steps), robot.time_s(), wall_s,
      static_cast<unsigned long long>(low_state.published()),
      wall_s > 0 ? static_cast<double>(low_state.published()) / wall_s : 0.0, static_cast<unsigned long long>(overruns),
      robot.instability_resets());
  std::printf("scenebot-sim: lowcmd received %llu, applied %llu, bad crc %llu, bad value %llu\n",
              static_cast<unsigned long long>(c.received), static_cast<unsigned long long>(c.applied),
              static_cast<unsigned long long>(c.bad_crc), static_cast<unsigned long long>(c.bad_value));
  if (o.lockstep) {
    std::printf("scenebot-sim: lock-step commands lost to a full queue %llu\n",
                static_cast<unsigned long long>(queue.overflowed()));
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-sim: the simulated G1 on rt/lowcmd / rt/lowstate (MuJoCo, loopback DDS)"};
  Options o;
  app.add_option("--scene", o.scene, "scene folder (with scene.xml) or MJCF file")->capture_default_str();
  st::add_service_flags(app, o.service, "YAML file with a `transport:` section");
  app.add_option("--rate-hz", o.rate_hz,
                 "rt/lowstate rate: physics runs at 200 Hz (dt 0.005 s) and each LowState carries a new step, "
                 "so 200 or a divisor of it (the real G1 sends ~500 Hz)")
      ->capture_default_str()
      ->check(CLI::Range(1, kPhysicsHz))
      ->check(CLI::Validator(
          [](const std::string& s) {
            int r = 0;
            try {
              r = std::stoi(s);
            } catch (const std::exception&) {
              return std::string("not an integer");
            }
            return r > 0 && kPhysicsHz % r == 0 ? std::string()
                                                : std::string("must divide 200 (physics steps per second)");
          },
          "DIVIDES 200"));
  auto* lockstep = app.add_flag("--lockstep", o.lockstep, "advance one physics step per received LowCmd (tests)");
  bool realtime = false;  // the default; the flag only documents it
  app.add_flag("--realtime", realtime, "real time: one physics step per 5 ms of wall clock (the default)")
      ->excludes(lockstep);
  app.add_flag("--imu-noise", o.imu_noise, "add a MEMS-like bias and white noise to both IMUs (truth otherwise)");
  app.add_flag("!--no-lidar", o.lidar, "do not cast and publish the head LiDAR (rt/scenebot/lidar)");
  auto* band = app.add_flag("--band", o.band, "hold the pelvis up with the elastic band from the start");
  app.add_option("--band-release-s", o.band_release_s, "release the band at this sim time (0: only on SIGUSR1)")
      ->needs(band)
      ->check(CLI::NonNegativeNumber);
  app.add_option("--start-pose", o.start_pose,
                 "X,Y,YAW: start the robot standing there (m, m, rad) instead of at the scene's origin")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--seconds", o.seconds, "wall-clock run time, 0 = until SIGINT/SIGTERM")->check(CLI::Range(0.0, 1e7));
  return st::run_service(app, argc, argv, "sim", [&] {
    std::signal(SIGUSR1, on_release);
    return run(o);
  });
}
