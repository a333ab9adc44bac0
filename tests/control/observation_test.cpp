#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "scenebot/control/observation.hpp"

namespace sc = scenebot::control;
namespace g1 = scenebot::robot::g1;

namespace {

scenebot::msg::ReferenceFrame identity_reference() {
  scenebot::msg::ReferenceFrame ref;
  ref.root_quat_wxyz = {1, 0, 0, 0};
  for (auto* p : {&ref.head_b, &ref.left_wrist_b, &ref.right_wrist_b}) p->quat_wxyz = {1, 0, 0, 0};
  return ref;
}

sc::RobotState default_state() {
  sc::RobotState s;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) s.q[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
  return s;
}

}  // namespace

TEST(ObservationLayout, DimensionsAndContiguousSegments) {
  const sc::Layout full(sc::Ablation{});
  EXPECT_EQ(full.dim(), 181u);
  const sc::Layout local(sc::Ablation{.local = true});
  EXPECT_EQ(local.dim(), 169u);
  EXPECT_FALSE(local.has(sc::Segment::kRootState));
  EXPECT_THROW(local.offset(sc::Segment::kRootState), std::out_of_range);
  std::size_t expect = 0;
  for (const auto& seg : sc::kSegments) {
    if (!full.has(seg.segment)) continue;
    EXPECT_EQ(full.offset(seg.segment), expect) << seg.name;
    expect += seg.size;
  }
  EXPECT_EQ(expect, full.dim());
  EXPECT_EQ(local.offset(sc::Segment::kPreviousAction), 169u - 29u);
}

TEST(Observation, KnownStateGivesKnownValues) {
  const sc::Ablation ablation;
  const sc::Layout layout(ablation);
  sc::RobotState s = default_state();
  s.q[3] += 0.25;  // left knee bent 0.25 beyond the default
  s.root_pos_w = {1.0, 2.0, 0.8};
  s.root_quat_w = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));  // facing +y
  auto ref = identity_reference();
  ref.root_pos_w = {1.0, 3.0, 0.8};  // 1 m ahead of the robot (in +y), i.e. +x in its own frame
  ref.contact_labels[4] = 1;         // left foot on terrain
  ref.joint_pos[0] = -0.3f;
  std::vector<float> prev(29, 0.0f), out(layout.dim());
  prev[5] = 0.5f;
  ASSERT_TRUE(sc::build_observation(layout, ablation, s, ref, prev, out));
  const std::size_t cmd = layout.offset(sc::Segment::kCommand);
  EXPECT_FLOAT_EQ(out[cmd + 0], -0.3f);
  // root position error in the robot frame: 1 m straight ahead
  EXPECT_NEAR(out[cmd + 57], 1.0, 1e-6);
  EXPECT_NEAR(out[cmd + 58], 0.0, 1e-6);
  // orientation error: the reference faces +x, the robot +y: a -90 degree yaw, 6D = [0 -1 0 1 0 0]
  EXPECT_NEAR(out[cmd + 60], 0.0, 1e-6);
  EXPECT_NEAR(out[cmd + 61], -1.0, 1e-6);
  EXPECT_NEAR(out[cmd + 63], 1.0, 1e-6);
  EXPECT_EQ(out[layout.offset(sc::Segment::kContactLabels) + 4], 1.0f);
  const std::size_t prop = layout.offset(sc::Segment::kProprioception);
  EXPECT_NEAR(out[prop + 3], 0.25, 1e-6);  // knee relative to the default pose
  EXPECT_NEAR(out[prop + 0], 0.0, 1e-6);
  EXPECT_NEAR(out[prop + 58 + 2], -1.0, 1e-6);  // gravity straight down in an upright root frame
  const std::size_t root = layout.offset(sc::Segment::kRootState);
  EXPECT_NEAR(out[root + 1], 2.0, 1e-6);
  EXPECT_EQ(out[layout.offset(sc::Segment::kPreviousAction) + 5], 0.5f);
}

TEST(Observation, AblationsZeroTheirLabels) {
  auto ref = identity_reference();
  for (auto& l : ref.contact_labels) l = 1;
  std::vector<float> prev(29, 0.0f);
  for (const auto& [ablation, zeroed] : {std::pair{sc::Ablation{.no_labels = true}, 10},
                                         std::pair{sc::Ablation{.no_foot_labels = true}, 4},
                                         std::pair{sc::Ablation{}, 0}}) {
    const sc::Layout layout(ablation);
    std::vector<float> out(layout.dim());
    ASSERT_TRUE(sc::build_observation(layout, ablation, default_state(), ref, prev, out));
    int zeros = 0;
    for (std::size_t i = 0; i < 10; ++i) zeros += out[layout.offset(sc::Segment::kContactLabels) + i] == 0.0f;
    EXPECT_EQ(zeros, zeroed);
  }
}

TEST(Observation, NonFiniteInputOrWrongSizesAreRefused) {
  const sc::Ablation ablation;
  const sc::Layout layout(ablation);
  std::vector<float> prev(29, 0.0f), out(layout.dim());
  sc::RobotState s = default_state();
  s.dq[7] = std::nan("");
  EXPECT_FALSE(sc::build_observation(layout, ablation, s, identity_reference(), prev, out));
  auto ref = identity_reference();
  ref.joint_vel[2] = INFINITY;
  EXPECT_FALSE(sc::build_observation(layout, ablation, default_state(), ref, prev, out));
  std::vector<float> short_out(layout.dim() - 1);
  EXPECT_FALSE(sc::build_observation(layout, ablation, default_state(), identity_reference(), prev, short_out));
  EXPECT_TRUE(sc::build_observation(layout, ablation, default_state(), identity_reference(), prev, out));
}
