// RayCaster against mj_ray (same hits, same geoms, same distances) on random rays through a
// random scene of every supported geom type, the robot's exclusion in the G1 scene, and the
// Livox-like LiDAR pattern.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/lidar.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/ray_caster.hpp"

namespace {

using scenebot::sim::LivoxPattern;
using scenebot::sim::RayCaster;

// A scene of random boxes, spheres, capsules, cylinders, ellipsoids at random orientations, a
// floor, a finite tilted plane, a heightfield, a free-floating box, and an invisible box.
std::string random_scene_xml(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-4, 4), z(0, 2.5), sz(0.05, 0.6), ang(-180, 180);
  std::ostringstream x;
  x << "<mujoco model=\"ray_parity\">\n<compiler angle=\"degree\"/>\n"
    << "<asset><hfield name=\"terrain\" nrow=\"17\" ncol=\"23\" size=\"1.5 1.0 0.4 0.1\"/></asset>\n"
    << "<worldbody>\n<geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/>\n"
    << "<geom name=\"tilted\" type=\"plane\" size=\"1 0.7 0.05\" pos=\"2 -3 1\" euler=\"30 -20 10\"/>\n"
    << "<geom name=\"terrain\" type=\"hfield\" hfield=\"terrain\" pos=\"-2.5 2.5 0.01\" euler=\"0 0 20\"/>\n"
    << "<geom name=\"ghost\" type=\"box\" size=\"1 1 1\" pos=\"0 0 1\" rgba=\"1 1 1 0\"/>\n";
  const char* types[] = {"box", "sphere", "capsule", "cylinder", "ellipsoid"};
  for (int i = 0; i < 40; ++i) {
    x << "<geom name=\"g" << i << "\" type=\"" << types[i % 5] << "\" size=\"" << sz(rng) << ' ' << sz(rng)
      << ' ' << sz(rng) << "\" pos=\"" << xy(rng) << ' ' << xy(rng) << ' ' << z(rng) << "\" euler=\""
      << ang(rng) << ' ' << ang(rng) << ' ' << ang(rng) << "\"/>\n";
  }
  x << "<body name=\"loose\" pos=\"0.5 -0.5 1.5\"><freejoint/>"
    << "<geom type=\"box\" size=\"0.3 0.2 0.1\"/><geom type=\"capsule\" size=\"0.1 0.3\" pos=\"0 0 0.4\"/></body>\n"
    << "</worldbody>\n</mujoco>\n";
  return x.str();
}

scenebot::sim::ModelPtr load_string(const std::string& xml) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("scenebot_ray_parity_" + std::to_string(::getpid()) + ".xml");
  {
    std::ofstream(path) << xml;
  }
  auto m = scenebot::sim::load_model(path.string());
  std::filesystem::remove(path);
  return m;
}

struct Parity {
  int rays = 0, hits = 0;
  double max_err = 0;
  std::map<int, int> hits_by_type;
};

Parity check_parity(const mjModel* m, const mjData* d, const RayCaster& rc, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ox(-6, 6), oz(-0.5, 4), u(-1, 1), len(0.2, 3);
  Parity p;
  for (int i = 0; i < n; ++i) {
    const double pnt[3] = {ox(rng), ox(rng), oz(rng)};
    double vec[3];
    double norm = 0;
    do {
      for (double& v : vec) v = u(rng);
      norm = std::sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]);
    } while (norm < 0.1 || norm > 1);
    const double scale = len(rng) / norm;  // not unit: distances are in units of |vec|
    for (double& v : vec) v *= scale;
    int g_ref = -2, g_ours = -2;
    const double d_ref = mj_ray(m, d, pnt, vec, nullptr, 1, -1, &g_ref);
    const double d_ours = rc.cast(pnt, vec, &g_ours);
    ++p.rays;
    EXPECT_EQ(g_ref, g_ours) << "ray " << i;
    EXPECT_EQ(d_ref < 0, d_ours < 0) << "ray " << i;
    if (d_ref >= 0 && d_ours >= 0) {
      const double err = std::fabs(d_ref - d_ours);
      p.max_err = std::max(p.max_err, err);
      EXPECT_LT(err, 1e-9) << "ray " << i;
      ++p.hits;
      if (g_ref >= 0) ++p.hits_by_type[m->geom_type[g_ref]];
    } else {
      EXPECT_EQ(d_ours, -1.0);
    }
  }
  return p;
}

TEST(RayCaster, MatchesMjRayOnRandomRays) {
  for (unsigned seed : {1u, 2u}) {
    auto m = load_string(random_scene_xml(seed));
    const int hf = m->geom_dataid[scenebot::sim::require_id(m.get(), mjOBJ_GEOM, "terrain")];
    const int nrow = m->hfield_nrow[hf], ncol = m->hfield_ncol[hf];
    for (int r = 0; r < nrow; ++r)
      for (int c = 0; c < ncol; ++c)
        m->hfield_data[m->hfield_adr[hf] + r * ncol + c] =
            static_cast<float>(0.5 + 0.5 * std::sin(0.7 * r) * std::cos(0.9 * c));
    auto d = scenebot::sim::make_data(m.get());
    // Move the free body so update() must pick up dynamic poses.
    d->qpos[0] = -1.0;
    d->qpos[2] = 2.0;
    d->qpos[3] = std::cos(0.4);
    d->qpos[4] = std::sin(0.4);
    mj_forward(m.get(), d.get());
    RayCaster rc(m.get());
    rc.update(d.get());
    const int ghost = scenebot::sim::require_id(m.get(), mjOBJ_GEOM, "ghost");
    for (int g : rc.geoms()) EXPECT_NE(g, ghost);

    const Parity p = check_parity(m.get(), d.get(), rc, 25000, 100 + seed);
    std::printf("seed %u: %d rays, %d hits, max |distance difference| %.3g\n", seed, p.rays, p.hits, p.max_err);
    for (int t : {mjGEOM_PLANE, mjGEOM_HFIELD, mjGEOM_SPHERE, mjGEOM_CAPSULE, mjGEOM_ELLIPSOID, mjGEOM_CYLINDER,
                  mjGEOM_BOX}) {
      const auto it = p.hits_by_type.find(t);
      const int count = it == p.hits_by_type.end() ? 0 : it->second;
      std::printf("  geom type %d: %d hits\n", t, count);
      EXPECT_GT(count, 20) << "geom type " << t << " barely exercised";
    }
    EXPECT_GT(p.hits, 5000);
  }
}

TEST(RayCaster, BatchEqualsSingle) {
  auto m = load_string(random_scene_xml(3));
  auto d = scenebot::sim::make_data(m.get());
  mj_forward(m.get(), d.get());
  RayCaster rc(m.get());
  rc.update(d.get());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const int n = 1000;
  std::vector<double> pnts(3 * n), vecs(3 * n), dist(n);
  std::vector<int> ids(n);
  for (auto& v : pnts) v = 3 * u(rng);
  for (auto& v : vecs) v = u(rng);
  rc.cast_batch(pnts.data(), vecs.data(), n, dist.data(), ids.data());
  for (int i = 0; i < n; ++i) {
    int g = -2;
    EXPECT_EQ(rc.cast(&pnts[3 * i], &vecs[3 * i], &g), dist[i]);
    EXPECT_EQ(g, ids[i]);
  }
  rc.cast_batch_from(pnts.data(), vecs.data(), n, dist.data(), nullptr);
  for (int i = 0; i < n; ++i) EXPECT_EQ(rc.cast(pnts.data(), &vecs[3 * i], nullptr), dist[i]);
}

bool under(const mjModel* m, int body, int root) {
  for (int b = body;; b = m->body_parentid[b]) {
    if (b == root) return true;
    if (b == 0) return false;
  }
}

TEST(RayCaster, G1RobotExcluded) {
  auto m = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1_flat.xml"));
  auto d = scenebot::sim::make_data(m.get());
  mj_forward(m.get(), d.get());
  const int pelvis = scenebot::sim::require_id(m.get(), mjOBJ_BODY, "pelvis");
  const int floor = scenebot::sim::require_id(m.get(), mjOBJ_GEOM, "floor");
  const int lidar = scenebot::sim::require_id(m.get(), mjOBJ_SITE, "lidar");
  RayCaster rc(m.get(), pelvis);
  rc.update(d.get());
  for (int g : rc.geoms()) EXPECT_FALSE(under(m.get(), m->geom_bodyid[g], pelvis)) << "geom " << g;
  const double* pos = d->site_xpos + 3 * lidar;
  // Straight down and a fan of downward rays: always the floor, at the site's height.
  const double down[3] = {0, 0, -1};
  int g = -2;
  const double x = rc.cast(pos, down, &g);
  EXPECT_EQ(g, floor);
  EXPECT_NEAR(x, pos[2], 1e-12);
  int robot_hits_unexcluded = 0;
  RayCaster all(m.get());
  all.update(d.get());
  for (int i = 0; i < 360; ++i) {
    const double a = i * 3.14159265358979 / 180;
    const double vec[3] = {0.3 * std::cos(a), 0.3 * std::sin(a), -1};
    rc.cast(pos, vec, &g);
    EXPECT_EQ(g, floor);
    // Without the exclusion the same caster agrees with mj_ray (the robot's meshes included).
    int g_ref = -2, g_all = -2;
    const double d_ref = mj_ray(m.get(), d.get(), pos, vec, nullptr, 1, -1, &g_ref);
    const double d_all = all.cast(pos, vec, &g_all);
    EXPECT_EQ(g_ref, g_all);
    EXPECT_NEAR(d_ref, d_all, 1e-9);
    if (g_all != floor) ++robot_hits_unexcluded;
  }
  std::printf("downward fan: %d of 360 rays hit the robot when it is not excluded\n", robot_hits_unexcluded);

  // Random rays around the robot, nothing excluded: the same as mj_ray, robot geoms included.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> oxy(-0.8, 0.8), oz(0.02, 1.6), u(-1, 1);
  int robot_hits = 0;
  double max_err = 0;
  for (int i = 0; i < 20000; ++i) {
    const double pnt[3] = {oxy(rng), oxy(rng), oz(rng)};
    const double vec[3] = {u(rng), u(rng), u(rng)};
    if (vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2] < 1e-4) continue;
    int g_ref = -2, g_all = -2;
    const double d_ref = mj_ray(m.get(), d.get(), pnt, vec, nullptr, 1, -1, &g_ref);
    const double d_all = all.cast(pnt, vec, &g_all);
    ASSERT_EQ(g_ref, g_all) << "ray " << i;
    if (d_ref >= 0) max_err = std::max(max_err, std::fabs(d_ref - d_all));
    robot_hits += g_all >= 0 && under(m.get(), m->geom_bodyid[g_all], pelvis);
    int g_ex = -2;
    rc.cast(pnt, vec, &g_ex);
    if (g_ex >= 0) {
      ASSERT_FALSE(under(m.get(), m->geom_bodyid[g_ex], pelvis));
    }
  }
  EXPECT_LT(max_err, 1e-9);
  EXPECT_GT(robot_hits, 1000);
  std::printf("G1 scene: 20000 random rays, %d hit the robot, max |distance difference| %.3g\n", robot_hits, max_err);

  // A whole scan: only the floor, never the robot.
  LivoxPattern lidar_pattern;
  const auto points = lidar_pattern.scan(rc, pos, d->site_xmat + 9 * lidar, 0.0);
  EXPECT_GT(points.size(), 1000u);
  for (const auto& p : points) {
    ASSERT_EQ(p.geom, floor);
    const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    EXPECT_GE(r, 0.1 - 1e-4);
    EXPECT_LE(r, 40.0 + 1e-3);
  }
}

TEST(Lidar, PatternShape) {
  LivoxPattern lp;
  std::vector<double> dirs0, dirs1;
  std::vector<float> off0, off1;
  lp.directions(0, dirs0, off0);
  lp.directions(1, dirs1, off1);
  const std::size_t n = off0.size();
  EXPECT_GE(n, 18000u);
  EXPECT_LE(n, 22000u);
  double el_min = 90, el_max = -90;
  std::array<int, 12> az_bins{};
  for (std::size_t i = 0; i < n; ++i) {
    const double* v = &dirs0[3 * i];
    EXPECT_NEAR(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 1.0, 1e-12);
    const double el = std::asin(v[2]) * 180 / 3.14159265358979323846;
    el_min = std::min(el_min, el);
    el_max = std::max(el_max, el);
    const double az = std::atan2(v[1], v[0]) + 3.14159265358979323846;
    ++az_bins[std::min<std::size_t>(11, static_cast<std::size_t>(az / (2 * 3.14159265358979323846) * 12))];
    EXPECT_GE(off0[i], 0.0f);
    EXPECT_LT(off0[i], 0.1f);
  }
  EXPECT_GE(el_min, -7.0 - 1e-9);
  EXPECT_LE(el_max, 52.0 + 1e-9);
  EXPECT_LT(el_min, -6.5);  // the whole band is covered
  EXPECT_GT(el_max, 51.5);
  for (int b : az_bins) EXPECT_NEAR(b, static_cast<double>(n) / 12, 0.05 * n / 12);  // 360 deg, evenly
  EXPECT_NE(dirs0, dirs1);  // non-repetitive
  // Time offsets are spread over the period, in order.
  for (std::size_t i = 1; i < n; ++i) EXPECT_LE(off0[i - 1], off0[i]);
  EXPECT_GT(off0.back(), 0.099f);
}

TEST(Lidar, ScanInBoxSeesWalls) {
  // Inside a 10 m room: every ray hits (walls, floor, ceiling), ranges are geometric.
  auto m = load_string(
      "<mujoco><worldbody><geom type=\"plane\" size=\"0 0 1\"/>"
      "<geom type=\"box\" size=\"5 0.1 3\" pos=\"0 5 3\"/><geom type=\"box\" size=\"5 0.1 3\" pos=\"0 -5 3\"/>"
      "<geom type=\"box\" size=\"0.1 5 3\" pos=\"5 0 3\"/><geom type=\"box\" size=\"0.1 5 3\" pos=\"-5 0 3\"/>"
      "<geom type=\"box\" size=\"5 5 0.1\" pos=\"0 0 6\"/></worldbody></mujoco>");
  auto d = scenebot::sim::make_data(m.get());
  mj_forward(m.get(), d.get());
  RayCaster rc(m.get());
  rc.update(d.get());
  LivoxPattern lp;
  const double pos[3] = {0, 0, 1.2};
  const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const auto points = lp.scan(rc, pos, eye, 0.35);
  EXPECT_EQ(points.size(), static_cast<std::size_t>(lp.config().points_per_scan));
  for (const auto& p : points) {
    EXPECT_LE(std::max(std::fabs(p.x), std::fabs(p.y)), 4.9f + 1e-3f);
    EXPECT_GT(p.intensity, 0.0f);
    EXPECT_LE(p.intensity, 1.0f);
  }
}

}  // namespace
