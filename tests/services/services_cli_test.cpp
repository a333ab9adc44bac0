// The services refuse bad input before they command anything: a corrupted policy file or one of
// another observation layout stops scenebot-policy with the file named and exit code 2; so does a
// missing, stale or corrupted reference file scenebot-reference; a bad launch file stops
// scenebot-launch with the file, line and field named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include <signal.h>

#include "scenebot/control/policy.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {
std::string bin(const std::string& name) { return scenebot::testing::bin_dir() + "/../" + name; }
fs::path temp_dir() {
  char tmpl[] = "/tmp/scenebot_services_cli_XXXXXX";
  return fs::path(mkdtemp(tmpl));
}
}  // namespace

TEST(PolicyCli, RefusesACorruptedFileAndAnotherLayout) {
  const fs::path dir = temp_dir();
  { std::ofstream(dir / "garbage.safetensors") << "this is not a policy"; }
  scenebot::testing::Process garbage(
      {bin("scenebot-policy"), (dir / "garbage.safetensors").string(), "--domain", "201"});
  EXPECT_EQ(garbage.wait(30s), 2);
  EXPECT_NE(garbage.output().find("garbage.safetensors: not a safetensors file"), std::string::npos)
      << garbage.output();
  EXPECT_EQ(garbage.output().find("50 Hz"), std::string::npos) << "it must not have started";

  const auto committed = fs::path(SCENEBOT_SOURCE_DIR) / "trainer/policies/stand/policy.safetensors";
  auto file = scenebot::control::SafeTensors::read(committed.string());
  file.metadata["layout_version"] = "1";  // the layout with absolute positions, refused
  file.write((dir / "v1.safetensors").string());
  scenebot::testing::Process other({bin("scenebot-policy"), (dir / "v1.safetensors").string(), "--domain", "201"});
  EXPECT_EQ(other.wait(30s), 2);
  EXPECT_NE(other.output().find("observation layout version 1, this build runs 2 to 3"), std::string::npos)
      << other.output();
  fs::remove_all(dir);
}

// scenebot-reference streams reference files (it computes no kinematics): a motion without one
// beside it, a reference file computed with other options, options given with a reference file,
// and a corrupted reference file each stop it with exit code 2 before it joins DDS, the remedy named.
TEST(ReferenceCli, AMotionWithoutItsReferenceFileNamesTheCommandThatWritesIt) {
  const fs::path dir = temp_dir();
  fs::copy_file(fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions/stand.csv", dir / "stand.csv");
  scenebot::testing::Process p(
      {bin("scenebot-reference"), (dir / "stand.csv").string(), "--fps", "30", "--domain", "201"});
  EXPECT_EQ(p.wait(30s), 2);
  EXPECT_NE(
      p.output().find("stand.csv is a motion, and this service computes no kinematics: write its reference file with "
                      "`scenebot reference-file " +
                      (dir / "stand.csv").string() + " --fps 30 -o " + (dir / "stand.reference.csv").string() + "`"),
      std::string::npos)
      << p.output();
  // the clip is read before any participant exists (transport::Service): nothing was streamed
  EXPECT_EQ(p.output().find("frames at 50 Hz"), std::string::npos) << "it must not have started\n" << p.output();
  fs::remove_all(dir);
}

TEST(ReferenceCli, OptionsOtherThanTheReferenceFileWasComputedWithAreRefused) {
  const fs::path stand = fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions/stand.csv";
  scenebot::testing::Process fps({bin("scenebot-reference"), stand.string(), "--fps", "50", "--domain", "201"});
  EXPECT_EQ(fps.wait(30s), 2);
  EXPECT_NE(
      fps.output().find("stand.reference.csv was computed from stand.csv at 30 fps, start_s 0, end_s 0, no labels, "
                        "not stand.csv at 50 fps"),
      std::string::npos)
      << fps.output();
  scenebot::testing::Process cut({bin("scenebot-reference"), stand.string(), "--start-s", "1", "--domain", "201"});
  EXPECT_EQ(cut.wait(30s), 2);
  EXPECT_NE(cut.output().find("not stand.csv at 30 fps, start_s 1"), std::string::npos) << cut.output();
  const fs::path reference = fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions/stand.reference.csv";
  scenebot::testing::Process both({bin("scenebot-reference"), reference.string(), "--fps", "30", "--domain", "201"});
  EXPECT_EQ(both.wait(30s), 2);
  EXPECT_NE(
      both.output().find("stand.reference.csv is a reference file: --fps, --start-s, --end-s and --labels were fixed"),
      std::string::npos)
      << both.output();
}

TEST(ReferenceCli, ACorruptedReferenceFileIsNamedWithLineAndColumn) {
  const fs::path dir = temp_dir();
  std::ifstream in(fs::path(SCENEBOT_SOURCE_DIR) / "deploy/motions/stand.reference.csv");
  std::ofstream out(dir / "bad.reference.csv");
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    if (++number == 10) line.replace(line.find(','), 1, ",x");  // joint_pos.left_hip_pitch of frame 0
    out << line << "\n";
  }
  out.close();
  scenebot::testing::Process p({bin("scenebot-reference"), (dir / "bad.reference.csv").string(), "--domain", "201"});
  EXPECT_EQ(p.wait(30s), 2);
  EXPECT_NE(p.output().find("bad.reference.csv:10: joint_pos.left_hip_pitch: 'x"), std::string::npos) << p.output();
  fs::remove_all(dir);
}

TEST(LaunchCli, BadLaunchFilesAreNamed) {
  const fs::path dir = temp_dir();
  { std::ofstream(dir / "typo.yaml") << "name: x\nservices:\n  - {name: a, comand: [true]}\n"; }
  scenebot::testing::Process typo({bin("scenebot-launch"), (dir / "typo.yaml").string()});
  EXPECT_EQ(typo.wait(30s), 2);
  EXPECT_NE(typo.output().find("typo.yaml:3: unknown field 'services[0].comand'"), std::string::npos) << typo.output();
  { std::ofstream(dir / "unset.yaml") << "services:\n  - name: a\n    command: [\"${SCENEBOT_SURELY_UNSET_VAR}\"]\n"; }
  scenebot::testing::Process unset({bin("scenebot-launch"), (dir / "unset.yaml").string()});
  EXPECT_EQ(unset.wait(30s), 2);
  EXPECT_NE(unset.output().find("unset.yaml:3: ${SCENEBOT_SURELY_UNSET_VAR} is not set"), std::string::npos)
      << unset.output();
  fs::remove_all(dir);
}

TEST(LaunchCli, RestartsACrashingServiceThenGivesUp) {
  const fs::path dir = temp_dir();
  {
    std::ofstream(dir / "crash.yaml") << "name: crash\ntransport: {domain_id: 202}\nservices:\n"
                                      << "  - {name: crasher, command: [sh, -c, 'exit 3'], max_restarts: 2}\n"
                                      << "  - {name: sleeper, command: [sleep, '30']}\n";
  }
  scenebot::testing::Process launch(
      {bin("scenebot-launch"), (dir / "crash.yaml").string(), "--seconds", "6", "--log-dir", (dir / "logs").string()});
  EXPECT_EQ(launch.wait(60s), 1) << "a service that was given up on: exit 1\n" << launch.output();
  const std::string out = launch.output();
  EXPECT_NE(out.find("restarted crasher (pid"), std::string::npos) << out;
  EXPECT_NE(out.find("restart 2)"), std::string::npos) << out;
  EXPECT_NE(out.find("crasher not restarted (2 restart(s) used)"), std::string::npos) << out;
  EXPECT_NE(out.find("sleeper: signal"), std::string::npos) << "the sleeper is stopped at the end\n" << out;
  fs::remove_all(dir);
}

// A launcher killed outright (SIGKILL: it cannot stop anything) takes its services with it: each
// service is told by the kernel (SIGTERM on its parent's death), none runs on unsupervised.
TEST(LaunchCli, AKilledLauncherLeavesNoServiceRunning) {
  const fs::path dir = temp_dir();
  const fs::path pid_file = dir / "sleeper.pid";
  {
    std::ofstream(dir / "sleep.yaml") << "name: sleep\ntransport: {domain_id: 203}\nservices:\n"
                                      << "  - {name: sleeper, command: [sh, -c, 'echo $$ > " << pid_file.string()
                                      << "; exec sleep 60']}\n";
  }
  scenebot::testing::Process launch(
      {bin("scenebot-launch"), (dir / "sleep.yaml").string(), "--log-dir", (dir / "logs").string()});
  pid_t pid = 0;
  for (int i = 0; i < 100 && pid == 0; ++i) {
    std::this_thread::sleep_for(50ms);
    std::ifstream in(pid_file);
    in >> pid;
  }
  ASSERT_GT(pid, 0) << launch.output();
  ASSERT_EQ(::kill(pid, 0), 0) << "the service runs";
  launch.kill_now(SIGKILL);
  launch.wait(10s);
  const auto ended = [pid] {  // no such process, or a zombie nobody reaped yet (the orphan's new parent)
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    if (!std::getline(stat, line)) return true;
    const auto close = line.rfind(')');
    return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
  };
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    std::this_thread::sleep_for(50ms);
    gone = ended();
  }
  EXPECT_TRUE(gone) << "service pid " << pid << " outlived its launcher";
  if (!gone) ::kill(pid, SIGKILL);
  fs::remove_all(dir);
}
