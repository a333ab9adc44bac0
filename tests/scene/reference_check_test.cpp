// The reference check (scenebot check): balance against the support polygon and the labels'
// reach, on the generated sit (it needs no shared data) and edits of it whose answer is known.
#include "scenebot/scene/reference_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>

#include "scenebot/motion/label_track.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "support/process.hpp"

namespace {

namespace fs = std::filesystem;
namespace sc = scenebot::scene;
namespace contact = scenebot::control::contact;
using scenebot::motion::RobotMotion;

class ReferenceCheck : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
    sit_ = scenebot::rl::generate_sit_motion(0.40);
    scene_ = sc::reconstruct(model_.get(), sit_);
  }
  static void TearDownTestSuite() { model_.reset(); }
  static scenebot::sim::ModelPtr model_;
  static RobotMotion sit_;
  static sc::Reconstruction scene_;
};
scenebot::sim::ModelPtr ReferenceCheck::model_;
RobotMotion ReferenceCheck::sit_;
sc::Reconstruction ReferenceCheck::scene_;

int pelvis_frames(const std::vector<contact::Labels>& labels) {
  int n = 0;
  for (const auto& l : labels) n += l[contact::label_index(contact::kPelvis, contact::kTerrain)];
  return n;
}

// The generated sit keeps the centre of mass over the soles until the pelvis is on the seat, and
// the seat the reconstruction finds holds it there: no frame outside, the seated frames held up
// by the pelvis, the body's weight behind the soles while it sits.
TEST_F(ReferenceCheck, TheGeneratedSitIsFeasibleOnItsSeat) {
  ASSERT_EQ(scene_.terrain.size(), 1u);
  EXPECT_TRUE(scene_.terrain[0].seat);
  EXPECT_NEAR(scene_.terrain[0].top_m, 0.40, 0.01);
  EXPECT_GT(pelvis_frames(scene_.labels), 75);  // 1.5 s of the 2 s seated
  const sc::ReferenceCheck c = sc::check_reference(model_.get(), sit_, scene_.labels, sc::scene_geometry(scene_));
  std::printf("%s\n", c.summary().c_str());
  EXPECT_TRUE(c.feasible()) << c.summary();
  EXPECT_EQ(c.frames_outside, 0);
  EXPECT_EQ(c.frames_flight, 0);
  EXPECT_EQ(c.frames_unreachable, 0);
  EXPECT_LT(c.worst_outside_m, -0.02);  // at least 2 cm inside the support throughout
  int seated = 0;
  for (const sc::FrameCheck& f : c.frames) seated += (f.supports >> contact::kPelvis) & 1u;
  EXPECT_EQ(seated, pelvis_frames(scene_.labels));
}

// Without its seat labels the same motion sits on nothing: the centre of mass is behind the
// soles for over a second mid-clip, and the check names that stretch.
TEST_F(ReferenceCheck, TheSitWithoutItsSeatIsInfeasibleWhereItSits) {
  const sc::ReferenceCheck c = sc::check_reference(model_.get(), sit_, {}, {});
  std::printf("%s\n", c.summary().c_str());
  ASSERT_FALSE(c.feasible());
  ASSERT_EQ(c.infeasible.size(), 1u);
  const sc::Span& s = c.infeasible[0];
  EXPECT_NE(s.why.find("balance"), std::string::npos) << s.why;
  EXPECT_GT(s.begin / sit_.fps, 2.5);  // the seated phase: 2.5-4.5 s
  EXPECT_LT(s.end / sit_.fps, 4.6);
  EXPECT_GT((s.end - s.begin) / sit_.fps, 1.0);
  EXPECT_GT(c.frames[static_cast<std::size_t>((s.begin + s.end) / 2)].com_outside_m, 0.05);
}

// A user moves and turns a clip: the check sees the same body over the same support.
TEST_F(ReferenceCheck, AMovedAndTurnedClipChecksTheSame) {
  const Eigen::AngleAxisd turn(M_PI / 2, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d shift(3.0, -1.0, 0.0);
  RobotMotion moved = sit_;
  for (int f = 0; f < moved.num_frames(); ++f) {
    moved.root_pos_w[f] = turn * sit_.root_pos_w[f] + shift;
    moved.root_quat_w[f] = Eigen::Quaterniond(turn) * sit_.root_quat_w[f];
  }
  sc::SceneGeometry geometry = sc::scene_geometry(scene_);
  for (sc::TerrainBox& b : geometry.terrain) {  // 90 degrees about z: x -> y, y -> -x
    const Eigen::Vector2d lo = (turn * Eigen::Vector3d(b.min.x(), b.min.y(), 0) + shift).head<2>();
    const Eigen::Vector2d hi = (turn * Eigen::Vector3d(b.max.x(), b.max.y(), 0) + shift).head<2>();
    b.min = lo.cwiseMin(hi), b.max = lo.cwiseMax(hi);
  }
  const sc::ReferenceCheck a = sc::check_reference(model_.get(), sit_, scene_.labels, sc::scene_geometry(scene_));
  const sc::ReferenceCheck b = sc::check_reference(model_.get(), moved, scene_.labels, geometry);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  double worst = 0;
  for (std::size_t f = 0; f < a.frames.size(); ++f) {
    worst = std::max({worst, std::abs(a.frames[f].zmp_outside_m - b.frames[f].zmp_outside_m),
                      std::abs(a.frames[f].com_outside_m - b.frames[f].com_outside_m)});
    EXPECT_EQ(a.frames[f].supports, b.frames[f].supports) << "frame " << f;
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(a.summary(), b.summary());
}

// Lifted half a metre the body stands on nothing; a pelvis label while it stands names a seat
// that is not there; labels of another length are refused.
TEST_F(ReferenceCheck, FlightAndLabelsOutOfReachAreNamed) {
  RobotMotion lifted = sit_;
  for (auto& p : lifted.root_pos_w) p.z() += 0.5;
  const sc::ReferenceCheck up = sc::check_reference(model_.get(), lifted, {}, {});
  EXPECT_EQ(up.frames_flight, lifted.num_frames());
  ASSERT_EQ(up.infeasible.size(), 1u);
  EXPECT_NE(up.infeasible[0].why.find("flight: 0.00-7.02 s"), std::string::npos) << up.infeasible[0].why;

  std::vector<contact::Labels> labels = scene_.labels;
  for (int f = 0; f < 50; ++f)
    labels[static_cast<std::size_t>(f)][contact::label_index(contact::kPelvis, contact::kTerrain)] = 1;
  const sc::ReferenceCheck c = sc::check_reference(model_.get(), sit_, labels, sc::scene_geometry(scene_));
  ASSERT_FALSE(c.feasible());
  EXPECT_EQ(c.frames_unreachable, 50);
  EXPECT_NE(c.summary().find("label: pelvis x terrain at 0.00-1.00 s out of reach"), std::string::npos) << c.summary();

  labels.pop_back();
  EXPECT_THROW(sc::check_reference(model_.get(), sit_, labels, {}), std::invalid_argument);
}

// The reference's pose through the terrain (check_collisions, MuJoCo's own geoms): the generated
// sit in its rebuilt seat has no stretch deeper than the allowance; the same seat moved 0.25 m
// toward the standing robot holds its legs inside it from the first frame, and the check names
// a leg body and the depth.
TEST_F(ReferenceCheck, AReferenceThroughItsTerrainIsACollision) {
  const fs::path dir = fs::temp_directory_path() / ("scenebot_collision_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sc::export_scene(scene_, sit_, (dir / "seat").string(), {});
  const auto scene = scenebot::sim::load_model((dir / "seat" / "scene.xml").string());
  sc::ReferenceCheck c = sc::check_reference(model_.get(), sit_, scene_.labels, sc::scene_geometry(scene_));
  sc::check_collisions(scene.get(), sit_, scene_.labels, c);
  std::printf("in its seat: %s\n", c.summary().c_str());
  EXPECT_TRUE(c.feasible()) << c.summary();

  sc::Reconstruction moved = scene_;
  for (auto& box : moved.terrain) {
    box.min.x() += 0.25;
    box.max.x() += 0.25;
  }
  sc::export_scene(moved, sit_, (dir / "moved").string(), {});
  const auto in_legs = scenebot::sim::load_model((dir / "moved" / "scene.xml").string());
  sc::ReferenceCheck m = sc::check_reference(model_.get(), sit_, scene_.labels, sc::scene_geometry(moved));
  sc::check_collisions(in_legs.get(), sit_, scene_.labels, m);
  std::printf("seat moved under the legs: %s\n", m.summary().c_str());
  EXPECT_FALSE(m.feasible());
  EXPECT_GT(m.frames_colliding, 25);
  EXPECT_GT(m.frames[0].penetration_m, 0.05f);  // standing, before any label
  bool named = false;
  for (const sc::Span& span : m.infeasible) {
    named = named || (span.begin == 0 && span.why.find("collision: 0.00-") == 0 &&
                      (span.why.find("knee") != std::string::npos || span.why.find("hip") != std::string::npos ||
                       span.why.find("ankle") != std::string::npos));
  }
  EXPECT_TRUE(named) << m.summary();
  fs::remove_all(dir);
}

// `scenebot check` on a scene folder: exit 0 and "feasible"; with its labels.csv zeroed, exit 3
// naming the stretch, and the PNG written; a folder that is no scene: exit 1 naming the file.
TEST_F(ReferenceCheck, TheCommandReadsAFolderAndExitsByTheVerdict) {
  const fs::path dir = fs::temp_directory_path() / ("scenebot_check_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sc::export_scene(scene_, sit_, (dir / "sit").string(), {});
  const std::string exe = scenebot::testing::bin_dir() + "/../scenebot";
  scenebot::testing::Process ok({exe, "check", (dir / "sit").string(), "-o", (dir / "out").string()});
  ASSERT_EQ(ok.wait(std::chrono::seconds(60)), 0) << ok.output();
  EXPECT_NE(ok.output().find("1 clip(s): 1 feasible, 0 infeasible"), std::string::npos) << ok.output();
  EXPECT_TRUE(fs::exists(dir / "out" / "sit_check.png"));

  std::vector<contact::Labels> zero(scene_.labels.size(), contact::Labels{});
  { std::ofstream(dir / "sit" / "labels.csv") << scenebot::motion::format_labels_csv(zero, scene_.fps); }
  scenebot::testing::Process bad({exe, "check", (dir / "sit").string()});
  EXPECT_EQ(bad.wait(std::chrono::seconds(60)), 3) << bad.output();
  EXPECT_NE(bad.output().find("INFEASIBLE"), std::string::npos) << bad.output();
  EXPECT_NE(bad.output().find("balance: "), std::string::npos) << bad.output();

  fs::remove(dir / "sit" / "scene.xml");
  scenebot::testing::Process missing({exe, "check", (dir / "sit").string()});
  EXPECT_EQ(missing.wait(std::chrono::seconds(60)), 1) << missing.output();
  EXPECT_NE(missing.output().find("not a scene folder (no scene.xml)"), std::string::npos) << missing.output();
  fs::remove_all(dir);
}

}  // namespace
