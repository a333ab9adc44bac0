// The readers of a scene folder's object_trajectory.csv (the magic force's reference) against rows
// ObjectAssist cannot use; regressions of tests/fuzz/fuzz_scene_folder.cpp, whose findings were a
// zero quaternion read as the zero rotation and a decreasing time_s read as a negative frame rate.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "scenebot/sim/object_assist.hpp"

namespace {

namespace fs = std::filesystem;
using scenebot::sim::ObjectTrajectory;

class ObjectTrajectoryCsv : public testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/scenebot_scene_folder_XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    path_ = (fs::path(dir) / "object_trajectory.csv").string();
  }
  void TearDown() override { fs::remove_all(fs::path(path_).parent_path()); }

  /// The reader's error for `rows` (after the header scene_export writes), or "" if it accepted them.
  std::string error_for(const std::string& rows) {
    std::ofstream(path_) << "# frame,time_s,x,y,z,qw,qx,qy,qz,grasped\n" << rows;
    try {
      ObjectTrajectory::read_csv(path_);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }

  std::string path_;
};

constexpr const char* kRow0 = "0,0,0.670796,0.515431,0.0919209,0.753082,0.00209326,-0.00182875,-0.657921,0\n";
constexpr const char* kRow1 = "1,0.02,0.670796,0.515431,0.0919209,0.753082,0.00209326,-0.00182875,-0.657921,0\n";

}  // namespace

TEST_F(ObjectTrajectoryCsv, ReadsWhatSceneExportWrites) {
  ASSERT_EQ(error_for(std::string(kRow0) + kRow1 + "2,0.04,0.7,0.5,0.1,1,0,0,0,1\r\n"), "");
  const ObjectTrajectory t = ObjectTrajectory::read_csv(path_);
  ASSERT_EQ(t.pos_w.size(), 3u);
  EXPECT_NEAR(t.fps, 50.0, 1e-9);
  EXPECT_NEAR(t.quat_w[0].norm(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(t.pos_w[2].x(), 0.7);
}

TEST_F(ObjectTrajectoryCsv, RefusesAQuaternionThatIsNotUnit) {
  // the fuzzer's row: a zero quaternion, which normalized() leaves at zero
  const std::string e = error_for("0,0,0.67,0.51,0.09,0,0,0,0,0\n");
  EXPECT_NE(e.find(path_ + ":2: quaternion norm 0.000000 is not 1"), std::string::npos) << e;
  EXPECT_NE(error_for(std::string(kRow0) + "1,0.02,0.67,0.51,0.09,0.5,0,0,0,0\n").find(":3: quaternion norm 0.5"),
            std::string::npos);
}

TEST_F(ObjectTrajectoryCsv, RefusesATimeThatDoesNotIncrease) {
  // the fuzzer's rows: time_s 0.08 then 0.06 gave fps -50
  const std::string e = error_for(std::string(kRow0) + "4,0.08,0.67,0.51,0.09,1,0,0,0,0\n3,0.06,0.67,0.51,0.09,1,0,0,0,0\n");
  EXPECT_NE(e.find(path_ + ":4: time_s 0.060000 does not follow the previous row's 0.080000"), std::string::npos) << e;
  EXPECT_NE(error_for(std::string(kRow0) + kRow0).find(":3: time_s 0.000000 does not follow"), std::string::npos);
  // two normal doubles a denormal apart: 1 / step overflows to inf
  EXPECT_NE(error_for("0,2.2250738585072014e-308,0.67,0.51,0.09,1,0,0,0,0\n1,2.225073858507202e-308,0.67,0.51,0.09,1,0,0,0,0\n")
                .find(":3: time_s step from the first row too small"),
            std::string::npos);
}

TEST_F(ObjectTrajectoryCsv, RefusesOtherSeparatorsAndExtraColumns) {
  EXPECT_NE(error_for("0;0;0.67;0.51;0.09;1;0;0;0;0\n").find(":2: expected 10 comma-separated numbers"), std::string::npos);
  EXPECT_NE(error_for("0,0,0.67,0.51,0.09,1,0,0,0,0,4,0.6\n").find(":2: more than 10 columns"), std::string::npos);
  EXPECT_NE(error_for("0,0,0.67,0.51,0.09,1,0,0,0\n").find(":2: expected 10 comma-separated numbers"), std::string::npos);
  EXPECT_NE(error_for("0,0,inf,0.51,0.09,1,0,0,0,0\n").find(":2: "), std::string::npos);
  EXPECT_NE(error_for("").find(path_ + ": no trajectory rows"), std::string::npos);
}
