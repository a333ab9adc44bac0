// scenebot-fusion: the root state at the IMU's rate on rt/scenebot/root_state, from the pelvis IMU
// and the LiDAR-inertial odometry (rt/scenebot/odometry). The IMU is read from rt/lowstate (the
// robot's own topic, 200-500 Hz): its tick is the clock the odometry stamps its scans with, so a
// late odometry pose can be replayed against the right IMU samples (the bridge's rt/scenebot/imu
// carries wall-clock stamps). See services/fusion/include/scenebot/services/state_fusion.hpp.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/services/state_fusion.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
namespace msg = scenebot::msg;

int run(const st::ServiceFlags& flags) {
  st::Service service("fusion", flags);
  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  st::Publisher<msg::RootState> out(participant, scenebot::topics::kRootState, st::Qos::sensor());
  scenebot::services::StateFusion fusion;
  std::mutex mutex;
  long imu_samples = 0, odometry_samples = 0, published = 0;
  st::Subscriber<msg::Odometry> odometry(participant, scenebot::topics::kOdometry, st::Qos::sensor(),
                                         [&](const msg::Odometry& od) {
                                           std::lock_guard lock(mutex);
                                           if (!od.imu_propagated) ++odometry_samples;
                                           fusion.add_odometry(od);
                                         });
  std::int64_t tick_base = 0;  // LowState.tick is a 32-bit millisecond counter: unwrapped here
  std::uint32_t last_tick = 0;
  long bad_crc = 0;
  st::Subscriber<unitree_hg::msg::LowState> imu(
      participant, scenebot::topics::kLowState, st::Qos::sensor(), [&](const unitree_hg::msg::LowState& s) {
        std::lock_guard lock(mutex);
        if (!scenebot::robot::crc_ok(s)) {
          ++bad_crc;
          return;
        }
        if (imu_samples > 0 && s.tick < last_tick && last_tick - s.tick > (1u << 31))
          tick_base += std::int64_t{1} << 32;
        last_tick = s.tick;
        ++imu_samples;
        msg::ImuSample sample;
        for (std::size_t k = 0; k < 4; ++k) sample.quat_wxyz[k] = s.imu_state.quaternion[k];
        for (std::size_t k = 0; k < 3; ++k) {
          sample.gyro_rad_s[k] = s.imu_state.gyroscope[k];
          sample.accel_m_s2[k] = s.imu_state.accelerometer[k];
        }
        const auto verdict = fusion.add_imu(static_cast<std::uint64_t>(tick_base + s.tick) * 1'000'000ull, sample);
        if (verdict == scenebot::services::ImuVerdict::kClockJump) {
          std::printf("scenebot-fusion: the LowState clock jumped to tick %u ms: started over, waiting for odometry\n",
                      s.tick);
          std::fflush(stdout);
        }
        // a duplicate or reordered sample moves nothing: no state is sent twice
        if (verdict != scenebot::services::ImuVerdict::kAccepted) return;
        if (const auto state = fusion.state()) {
          out.publish(*state);
          ++published;
        }
      });
  std::printf("scenebot-fusion: dds %s domain %d\n", std::string(st::to_string(transport.vendor)).c_str(),
              transport.domain_id);
  std::fflush(stdout);
  while (!st::Service::stop_requested()) {
    std::string detail;
    bool active = false;
    {
      std::lock_guard lock(mutex);
      active = published > 0;
      detail = std::to_string(imu_samples) + " IMU (" + std::to_string(bad_crc) + " bad CRC), " +
               std::to_string(odometry_samples) + " odometry, " + std::to_string(published) + " root states, " +
               std::to_string(fusion.clock_jumps()) + " clock jumps; yaw sigma " + std::to_string(fusion.yaw_sigma()) +
               " rad";
    }
    service.beat(active ? st::Lifecycle::kActive : st::Lifecycle::kInactive,
                 active ? detail : "waiting for odometry: " + detail);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::printf(
      "scenebot-fusion: %ld IMU samples, %ld odometry poses, %ld root states; clock jumps %llu, odometry from "
      "another clock %llu\n",
      imu_samples, odometry_samples, published, static_cast<unsigned long long>(fusion.clock_jumps()),
      static_cast<unsigned long long>(fusion.foreign_odometry()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-fusion: root state at 200 Hz from the pelvis IMU and the odometry"};
  st::ServiceFlags flags;
  st::add_service_flags(app, flags, "YAML file with a `transport:` section");
  return st::run_service(app, argc, argv, "fusion", [&] { return run(flags); });
}
