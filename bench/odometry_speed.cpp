// LiDAR-inertial odometry speed on one thread: milliseconds per 20,000-point scan of
// scenebot::odometry::LioEstimator (deskew, downsampling, iterated point-to-plane update against the
// voxel map, map update) over the synthetic walk of tests/odometry/walk_sequence.hpp in its enclosed
// yard (walls and a ceiling, so every ray of the 20,000 returns). Baselines measured in the same run
// on the same scans and the same local map (the estimator's own, copied out), with PCL 1.13:
//   (a) a kd-tree (KdTreeFLANN) built over the local map plus a 5-neighbour query per downsampled
//       point: what rebuilding a search structure every scan would cost, without any registration;
//   (b) PCL GICP of the full scan against the local map, started at the estimator's own answer
//       (DESIGN.md measured ~580 ms for 20k points against a 200k-point map).
// The goal is <= 20 ms per scan. Run it pinned to one core: `taskset -c 0 scenebot-bench-odometry`.
#include <CLI/CLI.hpp>

#include <sched.h>
#include <time.h>

// GCC 12 reports -Warray-bounds inside Eigen's umeyama (SSE loads of a Vector3f), instantiated by
// PCL's registration headers: a known false positive of its middle end, in third-party code only.
#pragma GCC diagnostic ignored "-Warray-bounds"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>

#include "../tests/odometry/walk_sequence.hpp"
#include "scenebot/odometry/lio_estimator.hpp"
#include "report.hpp"

namespace {

namespace od = scenebot::odometry;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// This thread's CPU time: beside the wall clock, what a scan costs when other work shares the core.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-odometry: ms per 20,000-point scan of the LiDAR-inertial odometry, beside PCL"};
  int scans = 300;
  int baseline_every = 50;
  int gicp_runs = 3;
  int points = 20000;
  app.add_option("--scans", scans, "scans of the 30 s walk to run (10 per second)")->check(CLI::Range(10, 300));
  app.add_option("--baseline-every", baseline_every, "measure the kd-tree baseline every this many scans")
      ->check(CLI::Range(1, 300));
  app.add_option("--gicp-runs", gicp_runs, "PCL GICP alignments to time (each ~0.5 s)")->check(CLI::Range(0, 20));
  app.add_option("--points", points, "LiDAR points per scan")->check(CLI::Range(1000, 200000));
  CLI11_PARSE(app, argc, argv);

  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  const int ncpu = sched_getaffinity(0, sizeof cpus, &cpus) == 0 ? CPU_COUNT(&cpus) : -1;
  std::printf("cpus available to this process: %d%s\n", ncpu, ncpu == 1 ? "" : " (pin with taskset -c 0 for one core)");

  od::testing::WalkOptions wo;
  wo.enclosed = true;
  wo.points_per_scan = points;
  od::testing::WalkSequence seq(wo);
  // scans cast up front, so only the odometry is timed
  std::vector<od::LidarScan> cloud(static_cast<std::size_t>(scans));
  for (int k = 0; k < scans; ++k) cloud[static_cast<std::size_t>(k)] = seq.scan(k);

  od::LioEstimator lio(od::LioConfig{});
  std::vector<double> ours_ms, ours_cpu_ms, kd_ms, imu_us;
  // per stage, in LioCounters::StageTimes order
  static constexpr std::array<const char*, 6> kStages = {"downsample", "IMU propagation", "deskew", "correspondences",
                                                         "update (residuals + solve)", "map insert + trim"};
  std::array<std::vector<double>, kStages.size()> stage_ms;
  double err2_sum = 0, err_max = 0;  // position error of each scan's state against the walk's truth
  std::vector<double> kd_ratio;
  double points_sum = 0, used_sum = 0;
  int timed = 0;
  std::size_t next_imu = 0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr gicp_target;
  pcl::PointCloud<pcl::PointXYZ>::Ptr gicp_source;
  Eigen::Matrix4f gicp_guess = Eigen::Matrix4f::Identity();
  for (int k = 0; k < scans; ++k) {
    const od::LidarScan& scan = cloud[static_cast<std::size_t>(k)];
    const double t_end = scan.stamp_s + od::testing::WalkSequence::kScanPeriod_s;
    while (next_imu < seq.imu().size() && seq.imu()[next_imu].t_s <= t_end + 1e-9) {
      const auto t0 = Clock::now();
      lio.add_imu(seq.imu()[next_imu++]);
      imu_us.push_back(1000 * ms_since(t0));
    }
    lio.add_scan(scan);
    const double cpu0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    const auto states = lio.process();
    const double ms = ms_since(t0);
    const double cpu_ms = thread_cpu_ms() - cpu0;
    if (states.empty() || lio.counters().last_iterations == 0) continue;  // the start
    ours_ms.push_back(ms);
    ours_cpu_ms.push_back(cpu_ms);
    const auto& st = lio.counters().last_stage_ms;
    const std::array<double, kStages.size()> stages = {st.downsample_ms, st.propagate_ms, st.deskew_ms,
                                                      st.correspondences_ms, st.update_ms, st.map_ms};
    for (std::size_t i = 0; i < stages.size(); ++i) stage_ms[i].push_back(stages[i]);
    const double err = (states.back().position_w - seq.truth_in_odometry_world(states.back().t_s).pos_w).norm();
    err2_sum += err * err;
    err_max = std::max(err_max, err);
    points_sum += lio.counters().last_points;
    used_sum += lio.counters().last_downsampled;
    ++timed;

    if (k % baseline_every == 0 || k == scans - 1) {
      // (a) a kd-tree over this local map, 5 neighbours for each downsampled point
      const auto map_points = lio.map().points();
      pcl::PointCloud<pcl::PointXYZ>::Ptr map(new pcl::PointCloud<pcl::PointXYZ>);
      map->reserve(map_points.size());
      for (const auto& p : map_points) map->push_back({p.x(), p.y(), p.z()});
      const auto& s = states.back();
      const Eigen::Isometry3d pelvis = Eigen::Translation3d(s.position_w) * s.quat_w;
      const Eigen::Isometry3d lidar_w = pelvis * seq.imu()[next_imu - 1].lidar_in_pelvis;
      const auto t1 = Clock::now();
      pcl::KdTreeFLANN<pcl::PointXYZ> tree;
      tree.setInputCloud(map);
      std::vector<int> idx(5);
      std::vector<float> d2(5);
      const std::size_t used = static_cast<std::size_t>(lio.counters().last_downsampled);
      const std::size_t stride = std::max<std::size_t>(1, scan.points.size() / std::max<std::size_t>(1, used));
      for (std::size_t i = 0; i < scan.points.size(); i += stride) {
        const auto& p = scan.points[i];
        const Eigen::Vector3d w = lidar_w * Eigen::Vector3d(p.x, p.y, p.z);
        tree.nearestKSearch(pcl::PointXYZ(static_cast<float>(w.x()), static_cast<float>(w.y()), static_cast<float>(w.z())), 5,
                            idx, d2);
      }
      kd_ms.push_back(ms_since(t1));
      kd_ratio.push_back(ms / kd_ms.back());
      if (k == scans - 1 || !gicp_target) {
        gicp_target = map;
        gicp_source.reset(new pcl::PointCloud<pcl::PointXYZ>);
        for (const auto& p : scan.points) gicp_source->push_back({p.x, p.y, p.z});
        gicp_guess = lidar_w.matrix().cast<float>();
      }
    }
  }

  // (b) PCL GICP of the last timed scan (all of its points) against the local map of that moment
  std::vector<double> gicp_ms;
  std::size_t gicp_map = 0, gicp_points = 0;
  if (gicp_target && gicp_runs > 0) {
    gicp_map = gicp_target->size();
    gicp_points = gicp_source->size();
    for (int r = 0; r < gicp_runs; ++r) {
      pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
      gicp.setInputSource(gicp_source);
      gicp.setInputTarget(gicp_target);
      gicp.setMaxCorrespondenceDistance(1.0);
      pcl::PointCloud<pcl::PointXYZ> aligned;
      const auto t0 = Clock::now();
      gicp.align(aligned, gicp_guess);
      gicp_ms.push_back(ms_since(t0));
    }
  }

  const double mean = std::accumulate(ours_ms.begin(), ours_ms.end(), 0.0) / std::max<std::size_t>(1, ours_ms.size());
  std::printf("\nLioEstimator, %d scans of the 30 s walk (enclosed yard), %.0f points per scan in range, %.0f used "
              "after downsampling, local map %zu points at the end\n",
              timed, points_sum / std::max(1, timed), used_sum / std::max(1, timed), lio.map().num_points());
  std::printf("| what | mean ms | p50 ms | p95 ms | max ms |\n|---|---:|---:|---:|---:|\n");
  std::printf("| ours: one scan (deskew, downsample, update, map) | %.2f | %.2f | %.2f | %.2f |\n", mean,
              percentile(ours_ms, 0.5), percentile(ours_ms, 0.95), percentile(ours_ms, 1.0));
  std::printf("| ours: one scan, this thread's CPU time | %.2f | %.2f | %.2f | %.2f |\n", mean_of(ours_cpu_ms),
              percentile(ours_cpu_ms, 0.5), percentile(ours_cpu_ms, 0.95), percentile(ours_cpu_ms, 1.0));
  const double kd_mean = std::accumulate(kd_ms.begin(), kd_ms.end(), 0.0) / std::max<std::size_t>(1, kd_ms.size());
  std::printf("| (a) PCL kd-tree build over the local map + 5-NN per used point (%zu times) | %.2f | %.2f | %.2f | %.2f |\n",
              kd_ms.size(), kd_mean, percentile(kd_ms, 0.5), percentile(kd_ms, 0.95), percentile(kd_ms, 1.0));
  if (!gicp_ms.empty()) {
    const double g = std::accumulate(gicp_ms.begin(), gicp_ms.end(), 0.0) / static_cast<double>(gicp_ms.size());
    std::printf("| (b) PCL GICP, %zu-point scan to a %zu-point map (%zu runs) | %.1f | %.1f | %.1f | %.1f |\n",
                gicp_points, gicp_map, gicp_ms.size(), g, percentile(gicp_ms, 0.5), percentile(gicp_ms, 0.95),
                percentile(gicp_ms, 1.0));
    std::printf("\nours / GICP = %.3f   [%.2f ms / %.1f ms]\n", mean / g, mean, g);
    scenebot::bench::report_ratio("odometry", "ms per scan, ours vs PCL GICP", mean / g, "PCL GICP of the same scan", NAN, 1.0);
  }
  std::printf("\nWhere a scan's time goes (wall clock per stage, ms; the stages' sum is %.2f of the %.2f ms mean):\n",
              [&] {
                double sum = 0;
                for (const auto& v : stage_ms) sum += mean_of(v);
                return sum;
              }(),
              mean);
  std::printf("| stage | mean ms | p50 ms | p95 ms | max ms | share of the mean |\n|---|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < kStages.size(); ++i) {
    std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.0f %% |\n", kStages[i], mean_of(stage_ms[i]),
                percentile(stage_ms[i], 0.5), percentile(stage_ms[i], 0.95), percentile(stage_ms[i], 1.0),
                100.0 * mean_of(stage_ms[i]) / std::max(mean, 1e-9));
  }
  std::printf("\naccuracy on this walk: RMS position error %.4f m (max %.4f m) over %d scan states\n",
              std::sqrt(err2_sum / std::max(1, timed)), err_max, timed);
  std::printf("ours / kd-tree baseline = %.2f (median of per-scan ratios)\n", percentile(kd_ratio, 0.5));
  scenebot::bench::report_ratio("odometry", "ms per scan, ours vs PCL kd-tree build + 5-NN", percentile(kd_ratio, 0.5), "PCL kd-tree + 5-NN over the map");
  std::printf("IMU propagation: %.1f us per sample (mean)\n",
              std::accumulate(imu_us.begin(), imu_us.end(), 0.0) / std::max<std::size_t>(1, imu_us.size()));
  std::printf("goal: <= 20 ms per 20,000-point scan on one core: %s (p95 %.2f ms wall, %.2f ms CPU)\n",
              percentile(ours_ms, 0.95) <= 20 ? "met" : "NOT met", percentile(ours_ms, 0.95), percentile(ours_cpu_ms, 0.95));
  return timed > 0 ? 0 : 1;
}
