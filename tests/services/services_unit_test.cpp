// The deployment services' cores without DDS: state fusion against a synthetic trajectory with a
// gyro bias and late odometry; the reference streamer's overrides, blends and hold; the policy
// runner's targets and its refusal of non-finite inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "scenebot/robot/g1.hpp"
#include "scenebot/services/policy_runner.hpp"
#include "scenebot/services/reference_streamer.hpp"
#include "scenebot/services/state_fusion.hpp"

namespace ss = scenebot::services;
namespace msg = scenebot::msg;
namespace g1 = scenebot::robot::g1;

namespace {

std::array<float, 4> wxyz(const Eigen::Quaterniond& q) {
  return {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
}

}  // namespace

TEST(StateFusion, TracksYawPositionAndVelocityWithAGyroBiasAndLateOdometry) {
  ss::StateFusion fusion;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  const double yaw_rate = 0.3, bias = 0.02, accel = 0.4, roll = 0.03, pitch = -0.05;
  const auto truth = [&](double t, Eigen::Quaterniond& q, Eigen::Vector3d& p, Eigen::Vector3d& v) {
    q = Eigen::AngleAxisd(yaw_rate * t, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
    p = Eigen::Vector3d(0.5 * accel * t * t, 0.1 * t, 0.78);
    v = Eigen::Vector3d(accel * t, 0.1, 0.0);
  };
  struct Pending {
    std::uint64_t deliver_ns;
    msg::Odometry odom;
  };
  std::vector<Pending> pending;
  double yaw2 = 0, pos2 = 0, vel2 = 0;
  int compared = 0;
  for (int k = 0; k <= 2000; ++k) {  // 10 s at 200 Hz
    const double t = k * 0.005;
    const auto ns = static_cast<std::uint64_t>(1e9 + t * 1e9);
    Eigen::Quaterniond q;
    Eigen::Vector3d p, v;
    truth(t, q, p, v);
    if (k % 20 == 0) {  // a scan every 0.1 s, delivered 30 ms after its stamp, yaw noise 5 mrad
      msg::Odometry od;
      od.stamp_ns = ns;
      const Eigen::Quaterniond noisy = Eigen::AngleAxisd(0.005 * n(rng), Eigen::Vector3d::UnitZ()) * q;
      od.quat_wxyz = {noisy.w(), noisy.x(), noisy.y(), noisy.z()};
      for (int i = 0; i < 3; ++i) {
        od.position_w[static_cast<std::size_t>(i)] = p[i] + 0.005 * n(rng);
        od.lin_vel_w[static_cast<std::size_t>(i)] = v[i] + 0.01 * n(rng);
      }
      od.pose_cov[35] = 0.005 * 0.005;
      pending.push_back({ns + 30'000'000, od});
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->deliver_ns <= ns) {
        fusion.add_odometry(it->odom);
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    // the IMU: its own orientation estimate has the right roll and pitch but a drifting yaw
    msg::ImuSample imu;
    imu.quat_wxyz = wxyz(Eigen::AngleAxisd(0.7 + 0.01 * t, Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
    const Eigen::Vector3d w_b = q.conjugate() * Eigen::Vector3d(0, 0, yaw_rate) + q.conjugate() * Eigen::Vector3d(0, 0, bias);
    const Eigen::Vector3d f_b = q.conjugate() * (Eigen::Vector3d(accel, 0, 0) + Eigen::Vector3d(0, 0, 9.81));
    for (int i = 0; i < 3; ++i) {
      imu.gyro_rad_s[static_cast<std::size_t>(i)] = static_cast<float>(w_b[i]);
      imu.accel_m_s2[static_cast<std::size_t>(i)] = static_cast<float>(f_b[i] + 0.02 * n(rng));
    }
    fusion.add_imu(ns, imu);
    const auto s = fusion.state();
    if (t < 2.0 || !s) continue;  // after the bias has been learned
    const Eigen::Quaterniond qe(s->quat_wxyz[0], s->quat_wxyz[1], s->quat_wxyz[2], s->quat_wxyz[3]);
    yaw2 += std::pow(qe.angularDistance(q), 2);
    pos2 += (Eigen::Vector3d(s->position_w[0], s->position_w[1], s->position_w[2]) - p).squaredNorm();
    vel2 += (Eigen::Vector3d(s->lin_vel_w[0], s->lin_vel_w[1], s->lin_vel_w[2]) - v).squaredNorm();
    ++compared;
  }
  ASSERT_GT(compared, 1500);
  const double ori = std::sqrt(yaw2 / compared), pos = std::sqrt(pos2 / compared), vel = std::sqrt(vel2 / compared);
  std::printf("fusion RMS: orientation %.4f rad, position %.4f m, velocity %.4f m/s, yaw-rate bias %.4f (true %.2f)\n", ori, pos,
              vel, fusion.yaw_bias(), bias);
  EXPECT_LT(ori, 0.006);
  EXPECT_LT(pos, 0.015);  // the odometry itself is 5 mm noisy
  EXPECT_LT(vel, 0.03);
  EXPECT_NEAR(fusion.yaw_bias(), bias, 0.005);
}

TEST(StateFusion, NothingBeforeTheFirstOdometryAndPropagatedSamplesIgnored) {
  ss::StateFusion fusion;
  msg::ImuSample imu;
  imu.quat_wxyz = {1, 0, 0, 0};
  imu.accel_m_s2 = {0, 0, 9.81f};
  fusion.add_imu(1000, imu);
  EXPECT_FALSE(fusion.state());
  msg::Odometry od;
  od.quat_wxyz = {1, 0, 0, 0};
  od.imu_propagated = true;
  fusion.add_odometry(od);
  EXPECT_FALSE(fusion.state());
  od.imu_propagated = false;
  od.position_w = {1, 2, 0.8};
  od.stamp_ns = 1000;
  fusion.add_odometry(od);
  fusion.add_imu(6000, imu);
  ASSERT_TRUE(fusion.state());
  EXPECT_NEAR(fusion.state()->position_w[1], 2.0, 1e-6);
}

namespace {

std::vector<msg::ReferenceFrame> ramp_clip(int frames) {
  std::vector<msg::ReferenceFrame> clip(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    auto& r = clip[static_cast<std::size_t>(f)];
    r.frame_index = static_cast<std::uint32_t>(f);
    r.joint_pos[3] = 0.01f * static_cast<float>(f);
    r.joint_vel[3] = 0.5f;
    r.root_pos_w = {0.02f * static_cast<float>(f) + 5.0f, 3.0f, 0.78f};
    r.root_lin_vel_w = {1.0f, 0, 0};
    r.root_quat_wxyz = wxyz(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())));
    r.head_b.quat_wxyz = r.left_wrist_b.quat_wxyz = r.right_wrist_b.quat_wxyz = {1, 0, 0, 0};
  }
  return clip;
}

}  // namespace

TEST(ReferenceStreamer, AnchorsOverridesBlendsAndHoldsTheEnd) {
  auto clip = ramp_clip(100);
  ss::anchor_at_origin(clip);
  EXPECT_NEAR(clip[0].root_pos_w[0], 0.0f, 1e-6);
  EXPECT_NEAR(clip[0].root_pos_w[1], 0.0f, 1e-6);
  EXPECT_NEAR(clip[50].root_pos_w[1], -1.0f, 1e-5);  // travelled +x facing +y: now -y... facing +x
  EXPECT_NEAR(clip[50].root_pos_w[0], 0.0f, 1e-5);
  ss::ReferenceStreamer s(ramp_clip(100), "ramp", 0.2);  // 10 ticks of blend
  EXPECT_EQ(s.next().frame_index, 0u);
  msg::ContactCommand labels;
  labels.mode = 0;
  labels.contact_labels[4] = labels.contact_labels[6] = 1;
  ASSERT_TRUE(s.command(labels));
  const auto f1 = s.next();
  EXPECT_EQ(f1.contact_labels[4], 1);
  EXPECT_EQ(f1.frame_index, 1u);
  // a whole commanded frame: blended in over 10 ticks from where the clip was
  msg::ContactCommand whole;
  whole.mode = 2;
  whole.frame = ramp_clip(1)[0];
  whole.frame.joint_pos[3] = 1.0f;
  whole.frame.root_quat_wxyz = {1, 0, 0, 0};
  ASSERT_TRUE(s.command(whole));
  const auto b1 = s.next();
  EXPECT_NEAR(b1.joint_pos[3], 0.01f + 0.1f * (1.0f - 0.01f), 1e-5);
  for (int i = 0; i < 8; ++i) s.next();
  const auto b10 = s.next();
  EXPECT_NEAR(b10.joint_pos[3], 1.0f, 1e-6);
  EXPECT_EQ(b10.clip, "command");
  EXPECT_EQ(b10.contact_labels[4], 1) << "the label override still applies";
  // release: back to the clip, blended, labels from the clip
  msg::ContactCommand release;
  release.mode = 1;
  ASSERT_TRUE(s.command(release));
  const auto r1 = s.next();
  EXPECT_GT(r1.joint_pos[3], 0.5f);
  EXPECT_EQ(r1.contact_labels[4], 0);
  for (int i = 0; i < 200; ++i) s.next();
  const auto end = s.next();
  EXPECT_TRUE(s.finished());
  EXPECT_EQ(end.frame_index, 99u);
  EXPECT_EQ(end.joint_vel[3], 0.0f);
  EXPECT_EQ(end.root_lin_vel_w[0], 0.0f);
  msg::ContactCommand bad;
  bad.mode = 9;
  EXPECT_FALSE(s.command(bad));
}

TEST(PolicyRunner, TargetsFromTheActorAndNoneFromNonFiniteInput) {
  namespace sc = scenebot::control;
  const sc::Ablation ablation{};
  const int obs = static_cast<int>(sc::Layout(ablation).dim());
  sc::Mlp::Layer layer;  // a linear policy: action j = 0.1 (constant)
  layer.weight = sc::Mlp::Matrix::Zero(29, obs);
  layer.bias = Eigen::VectorXf::Constant(29, 0.1f);
  ss::PolicyRunner runner(sc::Policy(ablation, std::vector<float>(static_cast<std::size_t>(obs), 0.0f),
                                     std::vector<float>(static_cast<std::size_t>(obs), 1.0f), sc::Mlp({layer}),
                                     std::vector<float>(29, -1.0f)));
  sc::RobotState state;
  state.root_pos_w = Eigen::Vector3d(0, 0, 0.78);
  msg::ReferenceFrame ref;
  ref.root_quat_wxyz = {1, 0, 0, 0};
  ref.root_pos_w = {0, 0, 0.78f};
  ref.head_b.quat_wxyz = ref.left_wrist_b.quat_wxyz = ref.right_wrist_b.quat_wxyz = {1, 0, 0, 0};
  msg::JointTargets out;
  ASSERT_TRUE(runner.step(state, ref, out));
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    EXPECT_NEAR(out.q[j], g1::kJoints[j].default_rad + 0.1 * g1::action_scale(j), 1e-6);
    EXPECT_NEAR(out.kp[j], g1::training_kp(j), 1e-3);
  }
  msg::JointTargets untouched;
  untouched.q.fill(7.0f);
  state.dq[4] = std::nan("");
  EXPECT_FALSE(runner.step(state, ref, untouched));
  EXPECT_EQ(untouched.q[0], 7.0f);
}
