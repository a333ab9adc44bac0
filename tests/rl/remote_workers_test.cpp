// Remote rollout workers for real (issue #24): the learner in one network namespace, a worker in
// each of two others, joined by a bridge (tests/support/netns.hpp), configured as README's "Running
// on two machines" says (unicast peers: SCENEBOT_INTERFACE, SCENEBOT_PEERS). One worker's link goes
// down mid-run: every iteration still completes, the rest on the other worker alone (as
// train.AKilledWorkerCostsThroughputOnly on loopback). SCENEBOT_TEST_DDS: the vendor of all three.
// Skips where network namespaces cannot be made (not root) or the shared data is absent.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "scenebot/core/data.hpp"
#include "support/netns.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using scenebot::testing::Hosts;
using scenebot::testing::Process;

namespace {

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 98;
}
std::string test_vendor() {
  const char* v = std::getenv("SCENEBOT_TEST_DDS");
  return v && *v ? v : "cyclonedds";
}
std::string bin(const std::string& name) { return scenebot::testing::bin_dir() + "/../" + name; }

}  // namespace

namespace {

using Table = std::vector<std::vector<std::string>>;
Table read_csv(const fs::path& path) { return scenebot::testing::read_csv_cells(path.string()); }

std::size_t column(const Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.at(0).size(); ++i) {
    if (t[0][i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

}  // namespace

TEST(TwoHosts, RemoteWorkersTrainAndACutLinkCostsThroughputOnly) {
  if (const auto why = Hosts::unavailable()) GTEST_SKIP() << *why;
  const auto clip = scenebot::data::shared_data_file("g1_lafan1_csv/walk1_subject1.csv");
  if (!clip) GTEST_SKIP() << "shared data not found (set SCENEBOT_DATA)";
  const int domain = test_domain();
  const std::string vendor = test_vendor();
  char tmpl[] = "/tmp/scenebot_remote_workers_XXXXXX";
  const fs::path dir(mkdtemp(tmpl));
  // train.AKilledWorkerCostsThroughputOnly's tiny task: 2 workers x 3 envs x 16 steps per iteration
  const fs::path cfg = dir / "train.yaml";
  {
    std::ofstream out(cfg);
    out << "seed: 3\niterations: 20\noutput: out\ncheckpoint_every: 4\nenvs: 6\nthreads: 2\nsteps_per_env: 16\n"
        << "worker_timeout_s: 4\nworkers: 2\n"
        << "ppo: {hidden: [32, 32], epochs: 3, minibatches: 2, init_noise_std: 0.5, torch_threads: 1}\n"
        << "transport: {domain_id: " << domain << "}\n"
        << "motions:\n  - {motion: " << *clip << ", fps: 30, end_s: 3}\n";
  }
  Hosts net("workers-" + vendor, {"learner", "worker-a", "worker-b"}, 25);
  // unicast peers across the link: each host its own address, the learner every worker's, a worker the learner's
  const auto env = [&](const std::string& host, const std::string& peers) {
    return std::map<std::string, std::string>{{"SCENEBOT_INTERFACE", net.address(host)}, {"SCENEBOT_PEERS", peers},
                                              {"SCENEBOT_DOMAIN", std::to_string(domain)}, {"SCENEBOT_DDS", vendor}};
  };
  Process learner(net.exec("learner", {bin("scenebot"), "train", cfg.string(), "--iterations", "8"},
                           env("learner", net.address("worker-a") + "," + net.address("worker-b"))));
  Process w1(net.exec("worker-a", {bin("scenebot-worker"), cfg.string(), "--name", "w1", "--envs", "3"},
                      env("worker-a", net.address("learner"))));
  Process w2(net.exec("worker-b", {bin("scenebot-worker"), cfg.string(), "--name", "w2", "--envs", "3"},
                      env("worker-b", net.address("learner"))));
  // both answer a few requests across the link, then worker-b's host is cut off while it rolls out
  ASSERT_TRUE(learner.wait_for_output("iteration 2:", 180s)) << learner.output() << "\n--- w1\n" << w1.output() << "\n--- w2\n" << w2.output();
  net.set_link("worker-b", false);
  ASSERT_EQ(learner.wait(300s), 0) << learner.output() << "\n--- w1\n" << w1.output();
  w1.kill_now(SIGTERM);
  EXPECT_EQ(w1.wait(20s), 0) << w1.output();
  w2.kill_now(SIGTERM);
  w2.wait(20s);
  const Table t = read_csv(dir / "out" / "metrics.csv");
  ASSERT_EQ(t.size(), 9u) << "every iteration completed\n" << learner.output();
  const auto batches = column(t, "batches");
  const auto samples = column(t, "samples");
  EXPECT_EQ(t[1][batches], "2") << "both workers, across the link";
  EXPECT_EQ(t[1][samples], "96");  // 2 workers x 3 envs x 16 steps
  EXPECT_EQ(t[8][batches], "1");   // after the cut: the worker still connected alone
  EXPECT_EQ(t[8][samples], "48");
  fs::remove_all(dir);
}
