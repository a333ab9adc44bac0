#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <stdexcept>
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
  EXPECT_EQ(full.version(), 3);
  EXPECT_EQ(full.dim(), 200u);
  const sc::Layout local(sc::Ablation{.local = true});
  EXPECT_EQ(local.dim(), 188u);
  EXPECT_FALSE(local.has(sc::Segment::kRootState));
  EXPECT_THROW(local.offset(sc::Segment::kRootState), std::out_of_range);
  for (const sc::Layout& layout : {full, local, sc::Layout(sc::Ablation{}, 2)}) {
    std::size_t expect = 0;
    for (const auto& seg : sc::kSegments) {
      if (!layout.has(seg.segment)) continue;
      EXPECT_EQ(layout.offset(seg.segment), expect) << seg.name;
      expect += seg.size;
    }
    EXPECT_EQ(expect, layout.dim());
  }
  EXPECT_EQ(local.offset(sc::Segment::kPreviousAction), 188u - 29u);
  EXPECT_EQ(full.offset(sc::Segment::kArmCommand), 57u);
  EXPECT_EQ(full.size(sc::Segment::kArmCommand), 28u);
  // layout 2, which committed policies may still hold: no arm references
  const sc::Layout v2(sc::Ablation{}, 2), v2_local(sc::Ablation{.local = true}, 2);
  EXPECT_EQ(v2.dim(), 172u);
  EXPECT_EQ(v2_local.dim(), 160u);
  EXPECT_FALSE(v2.has(sc::Segment::kArmCommand));
  EXPECT_EQ(v2.offset(sc::Segment::kContactLabels), 57u);
  EXPECT_THROW(sc::Layout(sc::Ablation{}, 1), std::invalid_argument);
  EXPECT_THROW(sc::Layout(sc::Ablation{}, 4), std::invalid_argument);
}

// Layout 3 carries every arm joint's reference angle and velocity (motor order 15-28); layout 2
// builds the same values without them.
TEST(Observation, ArmReferencesFromLayoutThreeOn) {
  const sc::Ablation ablation;
  auto ref = identity_reference();
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    ref.joint_pos[j] = 0.01f * static_cast<float>(j);
    ref.joint_vel[j] = -0.1f * static_cast<float>(j);
  }
  std::vector<float> prev(29, 0.0f);
  const sc::Layout v3(ablation, 3), v2(ablation, 2);
  std::vector<float> out3(v3.dim()), out2(v2.dim());
  ASSERT_TRUE(sc::build_observation(v3, ablation, default_state(), ref, prev, out3));
  ASSERT_TRUE(sc::build_observation(v2, ablation, default_state(), ref, prev, out2));
  const std::size_t arm = v3.offset(sc::Segment::kArmCommand);
  EXPECT_FLOAT_EQ(out3[arm + 0], 0.15f);   // left_shoulder_pitch, motor 15
  EXPECT_FLOAT_EQ(out3[arm + 13], 0.28f);  // right_wrist_yaw, motor 28
  EXPECT_FLOAT_EQ(out3[arm + 14], -1.5f);  // its velocity
  EXPECT_FLOAT_EQ(out3[arm + 27], -2.8f);
  EXPECT_FLOAT_EQ(out3[v3.offset(sc::Segment::kCommand) + 14], 0.14f);  // the command still ends at the waist
  // every other segment equal between the two layouts
  for (const auto& seg : sc::kSegments) {
    if (!v2.has(seg.segment)) continue;
    for (std::size_t k = 0; k < seg.size; ++k)
      EXPECT_EQ(out3[v3.offset(seg.segment) + k], out2[v2.offset(seg.segment) + k]) << seg.name << " " << k;
  }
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
  const std::size_t root = layout.offset(sc::Segment::kRootState);
  // root position error in the robot's heading frame: 1 m straight ahead
  EXPECT_NEAR(out[root + 0], 1.0, 1e-6);
  EXPECT_NEAR(out[root + 1], 0.0, 1e-6);
  // orientation error: the reference faces +x, the robot +y: a -90 degree yaw, 6D = [0 -1 0 1 0 0]
  EXPECT_NEAR(out[root + 3], 0.0, 1e-6);
  EXPECT_NEAR(out[root + 4], -1.0, 1e-6);
  EXPECT_NEAR(out[root + 6], 1.0, 1e-6);
  EXPECT_EQ(out[layout.offset(sc::Segment::kContactLabels) + 4], 1.0f);
  const std::size_t prop = layout.offset(sc::Segment::kProprioception);
  EXPECT_NEAR(out[prop + 3], 0.25, 1e-6);  // knee relative to the default pose
  EXPECT_NEAR(out[prop + 0], 0.0, 1e-6);
  EXPECT_NEAR(out[prop + 58 + 2], -1.0, 1e-6);  // gravity straight down in an upright root frame
  // no absolute position anywhere: the robot stands at y = 2, nothing reads 2
  for (float v : out) EXPECT_NE(v, 2.0f);
  EXPECT_EQ(out[layout.offset(sc::Segment::kPreviousAction) + 5], 0.5f);
}

TEST(Observation, AblationsZeroTheirLabels) {
  auto ref = identity_reference();
  for (auto& l : ref.contact_labels) l = 1;
  std::vector<float> prev(29, 0.0f);
  for (const auto& [ablation, zeroed] :
       {std::pair{sc::Ablation{.no_labels = true}, 10}, std::pair{sc::Ablation{.no_foot_labels = true}, 4},
        std::pair{sc::Ablation{}, 0}}) {
    const sc::Layout layout(ablation);
    std::vector<float> out(layout.dim());
    ASSERT_TRUE(sc::build_observation(layout, ablation, default_state(), ref, prev, out));
    int zeros = 0;
    for (std::size_t i = 0; i < 10; ++i) zeros += out[layout.offset(sc::Segment::kContactLabels) + i] == 0.0f;
    EXPECT_EQ(zeros, zeroed);
  }
}

// A demonstration recorded with labels, read by a run without (foot) labels: zeroing the ablated
// labels of the recorded observations gives exactly what the ablated run builds, step by step.
TEST(Observation, ZeroingAblatedLabelsAfterwardsGivesTheAblatedObservation) {
  auto ref = identity_reference();
  for (std::size_t i = 0; i < ref.contact_labels.size(); ++i) ref.contact_labels[i] = i % 3 != 0;
  std::vector<float> prev(29, 0.25f);
  sc::RobotState moved = default_state();
  moved.q[3] += 0.2;
  for (const sc::Ablation ablation : {sc::Ablation{.no_labels = true}, sc::Ablation{.no_foot_labels = true}}) {
    const sc::Layout layout(ablation);
    std::vector<float> recorded(2 * layout.dim()), ablated(2 * layout.dim());
    const std::span<float> rec(recorded), abl(ablated);
    ASSERT_TRUE(sc::build_observation(layout, sc::Ablation{}, default_state(), ref, prev, rec.first(layout.dim())));
    ASSERT_TRUE(sc::build_observation(layout, sc::Ablation{}, moved, ref, prev, rec.last(layout.dim())));
    ASSERT_TRUE(sc::build_observation(layout, ablation, default_state(), ref, prev, abl.first(layout.dim())));
    ASSERT_TRUE(sc::build_observation(layout, ablation, moved, ref, prev, abl.last(layout.dim())));
    ASSERT_NE(recorded, ablated);
    sc::zero_ablated_labels(layout, ablation, recorded);
    EXPECT_EQ(recorded, ablated) << (ablation.no_labels ? "no labels" : "no foot labels");
    EXPECT_THROW(sc::zero_ablated_labels(layout, ablation, rec.first(layout.dim() + 1)), std::invalid_argument);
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

// The same robot and reference moved 3 m and turned 90 degrees about z (as a user moves a clip)
// give the same observation: the policy cannot know where the world origin is.
TEST(Observation, AClipMovedAndTurnedGivesTheSameObservation) {
  const sc::Ablation ablation;
  const sc::Layout layout(ablation);
  sc::RobotState s = default_state();
  s.root_pos_w = {0.4, -0.2, 0.78};
  s.root_quat_w = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  s.root_lin_vel_w = {0.8, 0.1, -0.05};
  s.root_ang_vel_b = {0.1, -0.2, 0.3};
  auto ref = identity_reference();
  ref.root_pos_w = {0.5, -0.1, 0.8};
  const Eigen::Quaterniond ref_q(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()));
  ref.root_quat_wxyz = {float(ref_q.w()), float(ref_q.x()), float(ref_q.y()), float(ref_q.z())};
  std::vector<float> prev(29, 0.1f), before(layout.dim()), after(layout.dim());
  ASSERT_TRUE(sc::build_observation(layout, ablation, s, ref, prev, before));

  const Eigen::Quaterniond turn(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d shift(3.0, 0.0, 0.0);
  sc::RobotState moved = s;
  moved.root_pos_w = turn * s.root_pos_w + shift;
  moved.root_quat_w = turn * s.root_quat_w;
  moved.root_lin_vel_w = turn * s.root_lin_vel_w;
  auto moved_ref = ref;
  const Eigen::Vector3d rp = turn * Eigen::Vector3d(0.5, -0.1, 0.8) + shift;
  moved_ref.root_pos_w = {float(rp.x()), float(rp.y()), float(rp.z())};
  const Eigen::Quaterniond mq = turn * ref_q;
  moved_ref.root_quat_wxyz = {float(mq.w()), float(mq.x()), float(mq.y()), float(mq.z())};
  ASSERT_TRUE(sc::build_observation(layout, ablation, moved, moved_ref, prev, after));
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_NEAR(before[i], after[i], 2e-6) << "column " << i;
  // and the root state says something: the reference 0.1 m ahead and to the side, velocity in the body frame
  const std::size_t root = layout.offset(sc::Segment::kRootState);
  EXPECT_GT(std::abs(before[root + 0]) + std::abs(before[root + 1]), 0.1);
  EXPECT_NEAR(std::hypot(before[root + 9], before[root + 10], before[root + 11]), std::hypot(0.8, 0.1, 0.05), 1e-6);
}
