// Clock jumps in process, in the two estimators that run on the LowState tick's clock: StateFusion
// (scenebot-fusion) and LioEstimator (scenebot-odometry). A jump either way starts each over on the
// new clock; before, fusion froze on the old clock after a jump back (every new sample "out of
// order") and extrapolated across a jump ahead, and the odometry dropped every sample until the new
// clock passed the old one. The process-level checks are faults.ClockJumps* and faults.Restarts*.
#include <gtest/gtest.h>

#include <cmath>

#include "scenebot/odometry/lio_estimator.hpp"
#include "scenebot/services/state_fusion.hpp"

namespace ss = scenebot::services;
namespace od = scenebot::odometry;
namespace msg = scenebot::msg;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

msg::ImuSample still_imu() {
  msg::ImuSample imu;
  imu.quat_wxyz = {1, 0, 0, 0};
  imu.accel_m_s2 = {0.05f, 0, 9.81f};  // a small accelerometer bias: integrated over 100 s it is 250 m
  return imu;
}
msg::Odometry pose_at(std::uint64_t stamp_ns) {
  msg::Odometry od;
  od.stamp_ns = stamp_ns;
  od.position_w = {0, 0, 0.78};
  od.quat_wxyz = {1, 0, 0, 0};
  return od;
}
double offset_m(const msg::RootState& r) {
  return std::sqrt(r.position_w[0] * r.position_w[0] + r.position_w[1] * r.position_w[1] +
                   (r.position_w[2] - 0.78) * (r.position_w[2] - 0.78));
}

// 200 Hz for `n` samples from `t0_ms`, an odometry pose every 20 ms; the verdicts counted
struct Feed {
  int accepted = 0, stale = 0, jumps = 0;
};
Feed feed(ss::StateFusion& f, std::uint64_t t0_ms, int n) {
  Feed c;
  for (int k = 0; k < n; ++k) {
    const std::uint64_t t = (t0_ms + 5 * static_cast<std::uint64_t>(k)) * kMs;
    if (k % 4 == 0) f.add_odometry(pose_at(t));
    switch (f.add_imu(t, still_imu())) {
      case ss::ImuVerdict::kAccepted:
        ++c.accepted;
        break;
      case ss::ImuVerdict::kStale:
        ++c.stale;
        break;
      case ss::ImuVerdict::kClockJump:
        ++c.jumps;
        break;
    }
  }
  return c;
}

}  // namespace

TEST(StateFusionClock, DuplicatesAndReorderedSamplesAreStaleNotJumps) {
  ss::StateFusion f;
  EXPECT_EQ(feed(f, 20'000, 100).accepted, 100);
  const std::uint64_t last = (20'000 + 5 * 99) * kMs;
  EXPECT_EQ(f.add_imu(last, still_imu()), ss::ImuVerdict::kStale);              // duplicate
  EXPECT_EQ(f.add_imu(last - 5 * kMs, still_imu()), ss::ImuVerdict::kStale);    // reordered
  EXPECT_EQ(f.add_imu(last - 400 * kMs, still_imu()), ss::ImuVerdict::kStale);  // late, within clock_jump_s
  EXPECT_EQ(f.clock_jumps(), 0u);
  ASSERT_TRUE(f.state());
  EXPECT_EQ(f.state()->stamp_ns, last);
}

TEST(StateFusionClock, BackwardJumpStartsOverOnTheNewClock) {
  ss::StateFusion f;
  feed(f, 20'000, 200);
  ASSERT_TRUE(f.state());
  // the tick goes back 10 s: a restart, no state until the next pose on the new clock
  EXPECT_EQ(f.add_imu(10'000 * kMs, still_imu()), ss::ImuVerdict::kClockJump);
  EXPECT_FALSE(f.state()) << "no state held from the old clock";
  f.add_odometry(pose_at(20'990 * kMs));  // a late pose from the old clock
  EXPECT_EQ(f.foreign_odometry(), 1u);
  EXPECT_FALSE(f.state());
  const Feed c = feed(f, 10'005, 200);
  EXPECT_EQ(c.accepted, 200) << "new-clock samples are taken, not dropped as out of order";
  ASSERT_TRUE(f.state());
  EXPECT_EQ(f.state()->stamp_ns, (10'005 + 5 * 199) * kMs);
  EXPECT_LT(offset_m(*f.state()), 0.01);
  EXPECT_EQ(f.clock_jumps(), 1u);
}

TEST(StateFusionClock, ForwardJumpIsNotIntegratedAcross) {
  ss::StateFusion f;
  feed(f, 20'000, 200);
  EXPECT_EQ(f.add_imu(121'000 * kMs, still_imu()), ss::ImuVerdict::kClockJump);
  EXPECT_FALSE(f.state()) << "a state 100 s on would be 250 m off";
  f.add_odometry(pose_at(20'990 * kMs));  // older than the new clock's history can replay
  EXPECT_EQ(f.foreign_odometry(), 1u);
  feed(f, 121'005, 200);
  ASSERT_TRUE(f.state());
  EXPECT_LT(offset_m(*f.state()), 0.01);
  // a single glitched sample 1000 s ahead, then the normal clock: two restarts, then normal again
  const std::uint64_t next = 121'005 + 5 * 200;
  EXPECT_EQ(f.add_imu((next + 1'000'000) * kMs, still_imu()), ss::ImuVerdict::kClockJump);
  EXPECT_EQ(f.add_imu((next + 5) * kMs, still_imu()), ss::ImuVerdict::kClockJump);
  EXPECT_EQ(feed(f, next + 10, 100).accepted, 100);
  ASSERT_TRUE(f.state());
  EXPECT_LT(f.state()->stamp_ns, (next + 1'000'000) * kMs);
  EXPECT_LT(offset_m(*f.state()), 0.01);
  EXPECT_EQ(f.clock_jumps(), 3u);
}

TEST(LioEstimatorClock, AJumpEitherWayStartsOverAndTakesTheNewClock) {
  od::LioEstimator lio(od::LioConfig{});
  od::ImuSample s;
  s.accel_m_s2 = Eigen::Vector3d(0, 0, 9.81);
  for (int k = 0; k < 400; ++k) {
    s.t_s = 20.0 + 0.005 * k;
    lio.add_imu(s);
  }
  EXPECT_EQ(lio.counters().imu_samples, 400u);
  // a scan stamped on the old clock, queued when the clock goes back
  lio.add_scan(od::LidarScan{21.0, {{1, 0, 0, 0}}});
  // back 10 s: every later sample is taken (before: dropped until the clock passed 22 s again)
  for (int k = 0; k < 400; ++k) {
    s.t_s = 10.0 + 0.005 * k;
    lio.add_imu(s);
  }
  EXPECT_EQ(lio.counters().clock_jumps, 1u);
  EXPECT_EQ(lio.counters().imu_samples, 800u);
  EXPECT_EQ(lio.counters().imu_out_of_order, 0u);
  EXPECT_EQ(lio.status(), od::LioEstimator::Status::kInitializing);
  EXPECT_TRUE(lio.process().empty()) << "the old clock's scan was dropped with the jump";
  // a scan stamped far ahead of the IMU (the old clock, arriving late) is skipped, not queued for ever
  const auto skipped = lio.counters().scans_skipped;
  lio.add_scan(od::LidarScan{21.5, {{1, 0, 0, 0}}});
  EXPECT_EQ(lio.counters().scans_skipped, skipped + 1);
  // ahead 100 s
  s.t_s = 112.0;
  lio.add_imu(s);
  EXPECT_EQ(lio.counters().clock_jumps, 2u);
  EXPECT_EQ(lio.counters().imu_samples, 801u);
  // gaps below clock_jump_s stay gaps
  s.t_s = 112.5;
  lio.add_imu(s);
  EXPECT_EQ(lio.counters().clock_jumps, 2u);
  EXPECT_EQ(lio.counters().imu_gaps, 1u);
}

TEST(LioEstimatorClock, ConfigRefusesAJumpThresholdBelowTheGap) {
  od::LioConfig c;
  c.clock_jump_s = 0.05;  // below max_imu_gap_s 0.1
  try {
    od::LioEstimator lio(c);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("clock_jump_s"), std::string::npos) << e.what();
  }
}
