// `scenebot retarget` as a user runs it: a real clip in, a readable G1 motion out, and bad input
// refused with a message that names the file, a non-zero exit and no output file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scenebot/core/data.hpp"
#include "scenebot/motion/formats.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string scenebot_exe() { return scenebot::testing::bin_dir() + "/../scenebot"; }

fs::path temp_dir() {
  char tmpl[] = "/tmp/scenebot_cli_XXXXXX";
  return fs::path(mkdtemp(tmpl));
}

}  // namespace

TEST(RetargetCli, BvhToCsvAndNpz) {
  const auto bvh = scenebot::data::shared_data_file("lafan1_bvh/walk1_subject1_excerpt18.bvh");
  if (!bvh) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const fs::path dir = temp_dir();
  for (const char* name : {"walk.csv", "walk.npz"}) {
    scenebot::testing::Process p({scenebot_exe(), "retarget", *bvh, "-o", (dir / name).string()});
    ASSERT_EQ(p.wait(60s), 0) << p.output();
    EXPECT_NE(p.output().find("0 violations"), std::string::npos) << p.output();
  }
  const auto csv = scenebot::motion::read_g1_csv((dir / "walk.csv").string(), 50.0);
  const auto npz = scenebot::motion::read_motion_npz((dir / "walk.npz").string());
  EXPECT_EQ(csv.num_frames(), 29);  // 18 frames at 30 Hz = 0.567 s -> 29 frames at 50 Hz
  EXPECT_EQ(npz.num_frames(), 29);
  EXPECT_NEAR(npz.fps, 50.0, 1e-9);
  EXPECT_LT((csv.joint_pos[10] - npz.joint_pos[10]).cwiseAbs().maxCoeff(), 1e-5);  // npz is float32
  fs::remove_all(dir);
}

TEST(RetargetCli, BadInputNamesTheFileAndWritesNothing) {
  const fs::path dir = temp_dir();
  const fs::path bad = dir / "truncated.bvh";
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
  const fs::path out = dir / "out.csv";
  scenebot::testing::Process p({scenebot_exe(), "retarget", bad.string(), "-o", out.string()});
  EXPECT_EQ(p.wait(30s), 2) << p.output();
  EXPECT_NE(p.output().find(bad.string()), std::string::npos) << p.output();
  EXPECT_FALSE(fs::exists(out));

  // a good input with an output format we cannot write
  const auto bvh = scenebot::data::shared_data_file("lafan1_bvh/walk1_subject1_excerpt18.bvh");
  if (bvh) {
    const fs::path wrong = dir / "out.mp4";
    scenebot::testing::Process q({scenebot_exe(), "retarget", *bvh, "-o", wrong.string()});
    EXPECT_NE(q.wait(30s), 0);
    EXPECT_NE(q.output().find(".csv"), std::string::npos) << q.output();
    EXPECT_FALSE(fs::exists(wrong));
  }
  fs::remove_all(dir);
}
