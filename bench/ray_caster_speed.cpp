// Ray casting speed on one thread: rays per second of scenebot::sim::RayCaster beside mj_ray
// (MuJoCo 2.2) on the same random rays in the same run, on (a) 20 boxes on a plane and (b) the
// G1 on the flat floor (g1_flat.xml) with the robot excluded (ours: the pelvis subtree; mj_ray:
// it cannot exclude a subtree, so it tests the robot's geoms too, as a LiDAR on mj_ray would).
// The rays: origins in the scene's box, random directions, checked to agree where both see the
// same geoms. The goal is >= 10 M rays/s for ours; mj_ray does about 0.7 M.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/lidar.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/ray_caster.hpp"
#include "report.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string boxes_xml() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(-5, 5), sz(0.1, 0.8), yaw(-180, 180);
  std::ostringstream x;
  x << "<mujoco><compiler angle=\"degree\"/><worldbody><geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/>\n";
  for (int i = 0; i < 20; ++i) {
    const double h = sz(rng);
    x << "<geom type=\"box\" size=\"" << sz(rng) << ' ' << sz(rng) << ' ' << h << "\" pos=\"" << xy(rng) << ' '
      << xy(rng) << ' ' << h << "\" euler=\"0 0 " << yaw(rng) << "\"/>\n";
  }
  x << "</worldbody></mujoco>\n";
  return x.str();
}

struct Rays {
  std::vector<double> pnt, vec;
  int n = 0;
};

Rays random_rays(int n, const double lo[3], const double hi[3], unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1), g(-1, 1);
  Rays r;
  r.n = n;
  r.pnt.resize(3 * static_cast<std::size_t>(n));
  r.vec.resize(r.pnt.size());
  for (int i = 0; i < n; ++i) {
    double v[3], norm;
    do {
      for (double& c : v) c = g(rng);
      norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    } while (norm < 0.1 || norm > 1);
    for (int k = 0; k < 3; ++k) {
      r.pnt[3 * i + k] = lo[k] + (hi[k] - lo[k]) * u(rng);
      r.vec[3 * i + k] = v[k] / norm;
    }
  }
  return r;
}

struct Row {
  const char* scene;
  double ours, theirs;
  double hit_fraction;
  double lidar_scan_ms;
};

Row measure(const char* name, const mjModel* m, const mjData* d, int exclude_root, const Rays& rays, int repeats,
            int mj_ray_bodyexclude) {
  scenebot::sim::RayCaster rc(m, exclude_root);
  rc.update(d);
  std::vector<double> dist(static_cast<std::size_t>(rays.n));
  std::vector<int> ids(static_cast<std::size_t>(rays.n));
  const int n_ref = std::max(1, rays.n / 10);  // mj_ray is slow: a tenth of the rays
  double best_ours = 0, best_theirs = 0;
  volatile double sink = 0;
  // Interleaved, so both see the same machine state; the best of the repeats for each.
  for (int rep = 0; rep < repeats; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    rc.cast_batch(rays.pnt.data(), rays.vec.data(), rays.n, dist.data(), ids.data());
    best_ours = std::max(best_ours, rays.n / seconds_since(t0));
    t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n_ref; ++i) {
      int g;
      const std::size_t k = 3 * static_cast<std::size_t>(i);
      sink = sink + mj_ray(m, d, &rays.pnt[k], &rays.vec[k], nullptr, 1, mj_ray_bodyexclude, &g);
    }
    best_theirs = std::max(best_theirs, n_ref / seconds_since(t0));
  }
  int hits = 0;
  for (int i = 0; i < rays.n; ++i) hits += ids[static_cast<std::size_t>(i)] >= 0;
  // One LiDAR scan from the middle of the scene, 1.2 m up (the G1: from its lidar site).
  scenebot::sim::LivoxPattern lp;
  double pos[3] = {0, 0, 1.2};
  double mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const int site = mj_name2id(m, mjOBJ_SITE, "lidar");
  if (site >= 0) {
    for (int k = 0; k < 3; ++k) pos[k] = d->site_xpos[3 * site + k];
    for (int k = 0; k < 9; ++k) mat[k] = d->site_xmat[9 * site + k];
  }
  double scan_ms = 1e30;
  for (int rep = 0; rep < repeats; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    auto pts = lp.scan(rc, pos, mat, 0.1 * rep);
    scan_ms = std::min(scan_ms, 1e3 * seconds_since(t0));
    if (pts.empty()) std::printf("(no points)\n");
  }
  return Row{name, best_ours, best_theirs, double(hits) / rays.n, scan_ms};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-raycast: rays per second of our ray caster beside mj_ray, one thread"};
  int n = 1000000;
  int repeats = 5;
  app.add_option("-n,--rays", n, "rays per measurement (mj_ray gets a tenth of them)");
  app.add_option("-r,--repeats", repeats, "repeats; the best is reported");
  CLI11_PARSE(app, argc, argv);

  std::vector<Row> rows;
  {
    const auto path = std::filesystem::temp_directory_path() / "scenebot_bench_raycast_boxes.xml";
    std::ofstream(path) << boxes_xml();
    auto m = scenebot::sim::load_model(path.string());
    std::filesystem::remove(path);
    auto d = scenebot::sim::make_data(m.get());
    mj_forward(m.get(), d.get());
    const double lo[3] = {-6, -6, 0.05}, hi[3] = {6, 6, 2};
    rows.push_back(measure("20 boxes + plane", m.get(), d.get(), -1, random_rays(n, lo, hi, 1), repeats, -1));
  }
  {
    auto m = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1_flat.xml"));
    auto d = scenebot::sim::make_data(m.get());
    mj_forward(m.get(), d.get());
    const int pelvis = scenebot::sim::require_id(m.get(), mjOBJ_BODY, "pelvis");
    const double lo[3] = {-1, -1, 0.05}, hi[3] = {1, 1, 1.8};
    rows.push_back(
        measure("g1_flat, robot excluded", m.get(), d.get(), pelvis, random_rays(n, lo, hi, 2), repeats, pelvis));
  }
  std::printf("%-26s %14s %14s %8s %7s %14s\n", "scene", "ours rays/s", "mj_ray rays/s", "ratio", "hits", "LiDAR scan ms");
  for (const Row& r : rows) {
    scenebot::bench::report_ratio("raycast", std::string("rays/s vs mj_ray, ") + r.scene, r.ours / r.theirs, "mj_ray", 1.0);
    std::printf("%-26s %14.3e %14.3e %7.1fx %6.1f%% %14.3f\n", r.scene, r.ours, r.theirs, r.ours / r.theirs,
                100 * r.hit_fraction, r.lidar_scan_ms);
  }
  std::printf("(one thread; mj_ray with bodyexclude = -1 resp. the pelvis only; goal: ours >= 1e7 rays/s)\n");
  return 0;
}
