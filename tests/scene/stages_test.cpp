// The reconstruction's stages one at a time (trainer/scene/stages.hpp), on synthetic motions whose
// scenes are known: each stage's output from the previous stages', and what it must not do.
#include <gtest/gtest.h>

#include <cmath>

#include "scene/synthetic_motions.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "stages.hpp"

namespace {

namespace g1 = scenebot::robot::g1;
namespace sc = scenebot::scene;
namespace st = scenebot::scene::stages;
using scenebot::motion::RobotMotion;

class Stages : public testing::Test {
 protected:
  void SetUp() override { model_ = scenebot::sim::load_model(g1::asset_path("g1.xml")); }
  scenebot::sim::ModelPtr model_;
  sc::SceneConfig config_;
};

// The feet-and-seat stages up to the plateaus, as reconstruct() runs them.
void feet_and_plateaus(st::Context& x) {
  for (int l : {sc::kLeftFoot, sc::kRightFoot, sc::kPelvisLink}) st::add_terrain_edges(x, l);
  st::build_plateaus(x);
}

TEST_F(Stages, TerrainEdgesAreFeetAtRestOffTheFloor) {
  const RobotMotion motion = scenebot::test::stand_on_platform(0.25);
  st::Context x(model_.get(), motion, config_);
  for (int l : {sc::kLeftFoot, sc::kRightFoot, sc::kPelvisLink}) st::add_terrain_edges(x, l);
  // each foot stands on the platform for 2 s (frames 0-100), then on the floor (not an edge)
  ASSERT_EQ(x.r.edges.size(), 2u);
  for (const sc::Edge& e : x.r.edges) {
    EXPECT_TRUE(e.link == sc::kLeftFoot || e.link == sc::kRightFoot) << sc::link_name(e.link);
    EXPECT_EQ(e.scene, sc::kTerrain);
    EXPECT_EQ(e.begin, 0);
    EXPECT_GE(e.end, 100);  // the step starts at 2 s, slowly: released within 0.3 s
    EXPECT_LE(e.end, 115);
    EXPECT_NEAR(e.position_w.z(), 0.25, 0.01);  // the sole's lowest point on the platform
    EXPECT_FALSE(e.pruned);
  }
  // standing on the floor all along: no edge at all
  const RobotMotion on_the_floor = scenebot::test::stand_on_platform(0.0);
  st::Context floor(model_.get(), on_the_floor, config_);
  for (int l : {sc::kLeftFoot, sc::kRightFoot, sc::kPelvisLink}) st::add_terrain_edges(floor, l);
  EXPECT_TRUE(floor.r.edges.empty());
}

TEST_F(Stages, PlateausMergeTheFeetIntoOneBoxAtTheirHeight) {
  const RobotMotion motion = scenebot::test::stand_on_platform(0.25);
  st::Context x(model_.get(), motion, config_);
  feet_and_plateaus(x);
  ASSERT_EQ(x.r.terrain.size(), 1u);
  const sc::TerrainBox& box = x.r.terrain[0];
  EXPECT_NEAR(box.top_m, 0.25, 0.01);
  EXPECT_FALSE(box.seat);
  EXPECT_EQ(box.edges.size(), 2u);
  for (int ei : box.edges) {
    const sc::Edge& e = x.r.edges[static_cast<std::size_t>(ei)];
    EXPECT_EQ(e.support, 0);
    // each foot's square of foot_patch_m inside the box
    EXPECT_GE(e.position_w.x() - 0.5 * config_.foot_patch_m, box.min.x() - 1e-9);
    EXPECT_LE(e.position_w.x() + 0.5 * config_.foot_patch_m, box.max.x() + 1e-9);
    EXPECT_GE(e.position_w.y() - 0.5 * config_.foot_patch_m, box.min.y() - 1e-9);
    EXPECT_LE(e.position_w.y() + 0.5 * config_.foot_patch_m, box.max.y() + 1e-9);
  }
}

TEST_F(Stages, TheGraspFindsTheCarriedBoxAndNotTheStandingArms) {
  const RobotMotion motion = scenebot::test::carry();
  st::Context x(model_.get(), motion, config_);
  feet_and_plateaus(x);
  st::find_object(x);
  ASSERT_TRUE(x.r.object.has_value());
  const sc::ObjectModel& obj = *x.r.object;
  // the hands close in by 1 s and hold their span while the body walks (1-4 s)
  EXPECT_NEAR(obj.grasp_begin, 50, 15);
  EXPECT_GT(obj.grasp_end, 190);
  EXPECT_EQ(x.r.edges.size(), 2u);  // one object edge per hand
  for (const sc::Edge& e : x.r.edges) {
    EXPECT_EQ(e.scene, sc::kObject);
    EXPECT_TRUE(st::is_hand(e.link));
    EXPECT_FALSE(e.pruned) << e.prune_reason;
  }
  // between the hands all along the grasp
  for (int f = obj.grasp_begin; f < obj.grasp_end; f += 20) {
    const auto ff = static_cast<std::size_t>(f);
    const Eigen::Vector3d mid = 0.5 * (x.p[sc::kLeftWrist][ff] + x.p[sc::kRightWrist][ff]);
    EXPECT_LT((obj.pos_w[ff] - mid).head<1>().norm(), 0.5 * obj.size_m.x() + 1e-9) << "frame " << f;
    EXPECT_LT(std::abs(obj.pos_w[ff].y() - mid.y()), 0.01) << "frame " << f;
  }
  // hands that keep their span but never close in on anything (standing still): no object
  const RobotMotion standing = scenebot::test::stand_on_platform(0.0);
  st::Context idle(model_.get(), standing, config_);
  feet_and_plateaus(idle);
  st::find_object(idle);
  EXPECT_FALSE(idle.r.object.has_value());
}

// The carving cuts a plateau back before it drops a contact: the platform's box stretched by hand
// over where the robot later stands on the floor (its feet 0.25 m inside it) is cut to clear them,
// and both platform contacts live on.
TEST_F(Stages, CarvingCutsThePlateauBeforeItDropsAContact) {
  const RobotMotion motion = scenebot::test::stand_on_platform(0.25);
  st::Context x(model_.get(), motion, config_);
  feet_and_plateaus(x);
  ASSERT_EQ(x.r.terrain.size(), 1u);
  const double platform_max_x = x.r.terrain[0].max.x();
  x.r.terrain[0].max.x() = 1.5;  // now under the feet at x = 1 on the floor
  st::carve(x);
  ASSERT_EQ(x.r.terrain.size(), 1u);
  EXPECT_LT(x.r.terrain[0].max.x(), 1.0 - 0.05);             // cut past the floor-standing feet
  EXPECT_GE(x.r.terrain[0].max.x(), platform_max_x - 1e-9);  // no more than it must
  for (const sc::Edge& e : x.r.edges) EXPECT_FALSE(e.pruned) << sc::link_name(e.link) << ": " << e.prune_reason;
}

TEST_F(Stages, LabelsFollowTheLiveEdgesAndTheMapTheBoxes) {
  const RobotMotion motion = scenebot::test::stand_on_platform(0.25);
  st::Context x(model_.get(), motion, config_);
  feet_and_plateaus(x);
  st::find_object(x);
  st::carve(x);
  x.r.edges[0].pruned = true;  // a pruned edge labels nothing
  x.r.edges[0].prune_reason = "test";
  st::write_labels(x);
  st::build_elevation(x);
  ASSERT_EQ(x.r.labels.size(), x.nn);
  const sc::Edge& dropped = x.r.edges[0];
  const sc::Edge& kept = x.r.edges[1];
  const auto label = [](const sc::Edge& e) {
    return scenebot::control::contact::label_index(static_cast<sc::Link>(e.link), static_cast<sc::Scene>(e.scene));
  };
  EXPECT_EQ(x.r.labels[50][label(kept)], 1);
  EXPECT_EQ(x.r.labels[50][label(dropped)], 0);
  EXPECT_EQ(x.r.labels[190][label(kept)], 0);  // on the floor
  EXPECT_FLOAT_EQ(x.r.elevation.at(0.0, 0.0), static_cast<float>(x.r.terrain[0].top_m));
  EXPECT_EQ(x.r.elevation.at(1.0, 0.0), 0.0f);
  EXPECT_EQ(x.r.elevation.at(100.0, 0.0), 0.0f);  // off the map
}

}  // namespace
