// scenebot-odometry: LiDAR-inertial odometry of the pelvis (docs/ODOMETRY.md). Subscribes the head
// LiDAR (rt/scenebot/lidar, PointCloud_) and rt/lowstate (LowState_: the pelvis IMU in imu_state,
// the waist angles that carry the LiDAR in motor_state[12..14], the time in tick), publishes
// Odometry_ on rt/scenebot/odometry after every scan and IMU-propagated samples between scans
// (imu_propagated = true), and a heartbeat on rt/scenebot/health (service "odometry": inactive while
// it starts, active while tracking, error after a reset, finalized on exit).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "scenebot/core/config.hpp"
#include "scenebot/odometry/g1_sensors.hpp"
#include "scenebot/odometry/lio_estimator.hpp"
#include "scenebot/odometry/odometry_config.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
namespace od = scenebot::odometry;
using Clock = std::chrono::steady_clock;

struct Options {
  st::ServiceFlags service;
  double seconds = 0;
};

// Samples from the vendors' receive threads, taken by the main loop. Bounded: a stalled loop loses
// the oldest (counted), never the process's memory.
template <class T>
class Inbox {
 public:
  explicit Inbox(std::size_t capacity) : capacity_(capacity) {}
  void push(const T& v) {
    {
      std::lock_guard lock(mutex_);
      if (items_.size() >= capacity_) {
        items_.pop_front();
        ++overflowed_;
      }
      items_.push_back(v);
    }
    ready_->notify_one();
  }
  void take(std::vector<T>& out) {
    std::lock_guard lock(mutex_);
    out.assign(std::make_move_iterator(items_.begin()), std::make_move_iterator(items_.end()));
    items_.clear();
  }
  std::uint64_t overflowed() {
    std::lock_guard lock(mutex_);
    return overflowed_;
  }
  void notify_on(std::condition_variable* cv) { ready_ = cv; }

 private:
  std::size_t capacity_;
  std::mutex mutex_;
  std::deque<T> items_;
  std::uint64_t overflowed_ = 0;
  std::condition_variable* ready_ = nullptr;
};

// stamp: the state's time on the LowState tick's clock
scenebot::msg::Odometry to_msg(const od::PelvisState& s) {
  scenebot::msg::Odometry m;
  m.stamp_ns = static_cast<std::uint64_t>(std::llround(std::max(0.0, s.t_s) * 1e9));
  for (int k = 0; k < 3; ++k) {
    m.position_w[k] = s.position_w[k];
    m.lin_vel_w[k] = s.lin_vel_w[k];
    m.ang_vel_b[k] = s.ang_vel_b[k];
  }
  m.quat_wxyz = {s.quat_w.w(), s.quat_w.x(), s.quat_w.y(), s.quat_w.z()};
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      m.pose_cov[static_cast<std::size_t>(6 * r + c)] = s.pose_cov(r, c);
      m.twist_cov[static_cast<std::size_t>(6 * r + c)] = s.twist_cov(r, c);
    }
  }
  m.imu_propagated = s.imu_propagated;
  return m;
}

int run(const Options& o) {
  od::OdometryServiceConfig cfg;
  const std::string& file = o.service.config;
  st::Service service(
      "odometry", o.service,
      [&] {
        if (!file.empty()) {
          cfg = od::odometry_config_from_yaml(
              scenebot::config::yaml_section(scenebot::config::load_yaml_file(file), "odometry", file), file);
        }
      },
      std::chrono::milliseconds(100));
  od::LioEstimator lio(cfg.lio);
  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  std::condition_variable ready;
  std::mutex ready_mutex;
  Inbox<unitree_hg::msg::LowState> states(4000);  // 8 s at 500 Hz
  Inbox<scenebot::msg::PointCloud> clouds(8);
  states.notify_on(&ready);
  clouds.notify_on(&ready);
  st::Publisher<scenebot::msg::Odometry> odometry(participant, scenebot::topics::kOdometry, st::Qos::sensor());
  st::Subscriber<unitree_hg::msg::LowState> low_state(participant, scenebot::topics::kLowState, st::Qos::sensor(),
                                                      [&](const unitree_hg::msg::LowState& s) { states.push(s); });
  st::Subscriber<scenebot::msg::PointCloud> lidar(participant, scenebot::topics::kLidar, st::Qos::large_sensor(),
                                                  [&](const scenebot::msg::PointCloud& c) { clouds.push(c); });

  std::printf("scenebot-odometry: dds %s, domain %d, extrinsic %s, lidar time offset %g s\n",
              std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id,
              cfg.waist_extrinsic ? "waist (from LowState)" : "fixed (default pose)", cfg.lidar_time_offset_s);
  std::printf("scenebot-odometry: running");
  if (o.seconds > 0) std::printf(" for %g s", o.seconds);
  std::printf("\n");
  std::fflush(stdout);

  std::uint64_t bad_crc = 0, published_scans = 0, published_propagated = 0, states_seen = 0;
  std::uint64_t last_resets = 0, last_clock_jumps = 0;
  bool announced = false;
  // LowState.tick is a 32-bit millisecond counter: unwrapped here
  std::int64_t tick_base = 0;
  std::uint32_t last_tick = 0;
  bool have_tick = false;
  std::vector<unitree_hg::msg::LowState> state_batch;
  std::vector<scenebot::msg::PointCloud> cloud_batch;
  od::LidarScan scan;

  const auto wall0 = Clock::now();
  const auto end = o.seconds > 0
                       ? wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds))
                       : Clock::time_point::max();
  while (!st::Service::stop_requested() && Clock::now() < end) {
    {
      std::unique_lock lock(ready_mutex);
      ready.wait_for(lock, std::chrono::milliseconds(10));
    }
    states.take(state_batch);
    for (const auto& s : state_batch) {
      if (!scenebot::robot::crc_ok(s)) {
        ++bad_crc;
        continue;
      }
      if (have_tick && s.tick < last_tick && last_tick - s.tick > (1u << 31)) tick_base += std::int64_t{1} << 32;
      last_tick = s.tick;
      have_tick = true;
      od::ImuSample sample;
      sample.t_s = static_cast<double>(tick_base + s.tick) * 1e-3;
      for (int k = 0; k < 3; ++k) {
        sample.gyro_rad_s[k] = s.imu_state.gyroscope[static_cast<std::size_t>(k)];
        sample.accel_m_s2[k] = s.imu_state.accelerometer[static_cast<std::size_t>(k)];
      }
      if (cfg.waist_extrinsic) {
        sample.lidar_in_pelvis =
            od::g1_lidar_in_pelvis(s.motor_state[od::kWaistYawMotor].q, s.motor_state[od::kWaistRollMotor].q,
                                   s.motor_state[od::kWaistPitchMotor].q);
      }
      const std::uint64_t before = lio.counters().imu_samples;
      lio.add_imu(sample);
      if (lio.counters().imu_samples == before) continue;  // a re-sent state (lock-step) or out of order
      ++states_seen;
      if (states_seen % static_cast<std::uint64_t>(cfg.publish_propagated_every) == 0) {
        if (const auto latest = lio.latest()) {
          odometry.publish(to_msg(*latest));
          ++published_propagated;
        }
      }
    }
    clouds.take(cloud_batch);
    for (const auto& c : cloud_batch) {
      scan.stamp_s = static_cast<double>(c.stamp_ns) * 1e-9 + cfg.lidar_time_offset_s;
      scan.points.resize(c.points.size());
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const auto& p = c.points[i];
        scan.points[i] = {p.x, p.y, p.z, p.offset_time_s};
      }
      lio.add_scan(scan);
    }
    for (const auto& s : lio.process()) {
      odometry.publish(to_msg(s));
      ++published_scans;
      if (!announced) {
        std::printf("scenebot-odometry: tracking at t %.3f s, start height %.3f m, map %zu points\n", s.t_s,
                    lio.start_height_m(), lio.map().num_points());
        std::fflush(stdout);
        announced = true;
      }
    }
    const auto& n = lio.counters();
    if (n.clock_jumps != last_clock_jumps) {
      last_clock_jumps = n.clock_jumps;
      announced = false;
      std::printf("scenebot-odometry: the LowState clock jumped: started over (jump %llu)\n",
                  static_cast<unsigned long long>(n.clock_jumps));
      std::fflush(stdout);
    }
    if (n.resets != last_resets) {
      last_resets = n.resets;
      announced = false;
      std::printf("scenebot-odometry: non-finite state, started over (reset %llu)\n",
                  static_cast<unsigned long long>(n.resets));
      std::fflush(stdout);
      service.beat(st::Lifecycle::kError, "non-finite state: started over");
    }
    char detail[200];
    std::snprintf(detail, sizeof detail, "%s, scans %llu registered %llu unmatched %llu, map %zu points, bad crc %llu",
                  od::to_string(lio.status()), static_cast<unsigned long long>(n.scans_received),
                  static_cast<unsigned long long>(n.scans_registered),
                  static_cast<unsigned long long>(n.scans_unmatched), lio.map().num_points(),
                  static_cast<unsigned long long>(bad_crc));
    service.beat(
        lio.status() == od::LioEstimator::Status::kTracking ? st::Lifecycle::kActive : st::Lifecycle::kInactive,
        detail);
  }
  const auto& n = lio.counters();
  std::printf(
      "scenebot-odometry: lowstate %llu (bad crc %llu, out of order %llu, gaps %llu, lost to a full inbox %llu), "
      "scans %llu (registered %llu, unmatched %llu, skipped %llu, lost to a full inbox %llu), resets %llu, clock jumps "
      "%llu\n",
      static_cast<unsigned long long>(states_seen), static_cast<unsigned long long>(bad_crc),
      static_cast<unsigned long long>(n.imu_out_of_order), static_cast<unsigned long long>(n.imu_gaps),
      static_cast<unsigned long long>(states.overflowed()), static_cast<unsigned long long>(n.scans_received),
      static_cast<unsigned long long>(n.scans_registered), static_cast<unsigned long long>(n.scans_unmatched),
      static_cast<unsigned long long>(n.scans_skipped), static_cast<unsigned long long>(clouds.overflowed()),
      static_cast<unsigned long long>(n.resets), static_cast<unsigned long long>(n.clock_jumps));
  std::printf("scenebot-odometry: published %llu after scans, %llu IMU-propagated\n",
              static_cast<unsigned long long>(published_scans), static_cast<unsigned long long>(published_propagated));
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "scenebot-odometry: LiDAR-inertial odometry of the G1's pelvis (rt/scenebot/lidar + rt/lowstate -> "
      "rt/scenebot/odometry)"};
  Options o;
  st::add_service_flags(
      app, o.service, "YAML file with `transport:` and `odometry:` sections (services/odometry/config/odometry.yaml)");
  app.add_option("--seconds", o.seconds, "wall-clock run time, 0 = until SIGINT/SIGTERM")->check(CLI::Range(0.0, 1e7));
  return st::run_service(app, argc, argv, "odometry", [&] { return run(o); });
}
