// Reference files from the offline tools: the committed deploy/motions/stand.reference.csv is what
// `scenebot reference-file` writes for stand.csv today (byte for byte: it is current), and the
// reference `scenebot reconstruct` writes into its folder is the one scenebot-reference finds beside
// that folder's motion.csv and starts streaming.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scenebot/motion/label_track.hpp"
#include "scenebot/motion/reference_file.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace sm = scenebot::motion;

namespace {

std::string bin(const std::string& name) { return scenebot::testing::bin_dir() + "/../" + name; }

fs::path temp_dir() {
  char tmpl[] = "/tmp/scenebot_reference_cli_XXXXXX";
  return fs::path(mkdtemp(tmpl));
}

std::string bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(ReferenceFileCli, TheCommittedStandReferenceIsCurrent) {
  const fs::path dir = temp_dir();
  const fs::path motions = fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions";
  scenebot::testing::Process p({bin("scenebot"), "reference-file", (motions / "stand.csv").string(), "--fps", "30",
                                "-o", (dir / "stand.reference.csv").string()});
  ASSERT_EQ(p.wait(120s), 0) << p.output();
  const std::string fresh = bytes_of(dir / "stand.reference.csv");
  EXPECT_EQ(fresh, bytes_of(motions / "stand.reference.csv"))
      << "deploy/motions/stand.reference.csv is stale: rewrite it with `scenebot reference-file "
         "deploy/motions/stand.csv "
         "--fps 30` (the launch files stream it)";
  const sm::ReferenceClip clip = sm::read_reference_file((dir / "stand.reference.csv").string());
  EXPECT_EQ(clip.clip, "stand");
  EXPECT_EQ(clip.frames.size(), 149u) << "90 frames at 30 Hz (2.97 s) are 149 at 50 Hz";
  EXPECT_NEAR(clip.frames[0].root_pos_w[2], 0.7842f, 1e-6f);
  fs::remove_all(dir);
}

TEST(ReferenceFileCli, ReconstructWritesTheReferenceTheServiceStreams) {
  const fs::path dir = temp_dir();
  const fs::path motion = fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions/stand.csv";
  scenebot::testing::Process reconstruct(
      {bin("scenebot"), "reconstruct", motion.string(), "--input-fps", "30", "-o", (dir / "stand").string()});
  ASSERT_EQ(reconstruct.wait(300s), 0) << reconstruct.output();
  const sm::ReferenceClip clip = sm::read_reference_file((dir / "stand/motion.reference.csv").string());
  EXPECT_EQ(clip.source, (sm::ReferenceSource{"motion.csv", 50, 0, 0, "labels.csv"}));
  EXPECT_EQ(clip.frames.size(), sm::read_labels_csv((dir / "stand/labels.csv").string()).size());

  scenebot::testing::Process service({bin("scenebot-reference"), (dir / "stand/motion.csv").string(), "--fps", "50",
                                      "--labels", (dir / "stand/labels.csv").string(), "--domain", "204"});
  EXPECT_TRUE(service.wait_for_output(std::to_string(clip.frames.size()) + " frames at 50 Hz", 30s))
      << service.output();
  service.kill_now(SIGINT);
  EXPECT_EQ(service.wait(30s), 0) << service.output();
  fs::remove_all(dir);
}
