// scenebot_odometry in process: config validation (every bad field named), the G1 sensor frames
// against MuJoCo, the voxel map against brute force, the estimator's lifecycle and input checks, and
// its accuracy on a 30 s synthetic walk onto a platform against the exact ground truth
// (tests/odometry/walk_sequence.hpp), with the paper's figures as bounds.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <string>

#include "scenebot/core/config.hpp"
#include "scenebot/odometry/g1_sensors.hpp"
#include "scenebot/odometry/lio_estimator.hpp"
#include "scenebot/odometry/odometry_config.hpp"
#include "scenebot/odometry/voxel_map.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/lidar.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/ray_caster.hpp"
#include "scenebot/sim/sim_robot.hpp"
#include "walk_sequence.hpp"

namespace {

namespace od = scenebot::odometry;
namespace fs = std::filesystem;
using Eigen::Vector3d;
using od::testing::WalkOptions;
using od::testing::WalkSequence;

bool contains_regex(const std::string& text, const std::string& pattern) {
  return std::regex_search(text, std::regex(pattern));
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

// ------------------------------------------------------------------------------------------------
// configuration

TEST(LioConfig, DefaultsAreValid) {
  EXPECT_NO_THROW(od::LioConfig{}.validate());
  EXPECT_NO_THROW(od::LioEstimator(od::LioConfig{}));
}

TEST(LioConfig, EveryBadFieldThrowsNamingIt) {
  struct Case {
    const char* field;
    void (*spoil)(od::LioConfig&);
  };
  const Case cases[] = {
      {"imu_in_pelvis", [](od::LioConfig& c) { c.imu_in_pelvis.linear() *= 2; }},
      {"gravity_m_s2", [](od::LioConfig& c) { c.gravity_m_s2 = 0; }},
      {"gyro_noise_rad_s_per_sqrt_hz", [](od::LioConfig& c) { c.gyro_noise_rad_s_per_sqrt_hz = -1; }},
      {"accel_noise_m_s2_per_sqrt_hz", [](od::LioConfig& c) { c.accel_noise_m_s2_per_sqrt_hz = NAN; }},
      {"gyro_bias_walk_rad_s2_per_sqrt_hz", [](od::LioConfig& c) { c.gyro_bias_walk_rad_s2_per_sqrt_hz = 0; }},
      {"accel_bias_walk_m_s3_per_sqrt_hz", [](od::LioConfig& c) { c.accel_bias_walk_m_s3_per_sqrt_hz = INFINITY; }},
      {"init_duration_s", [](od::LioConfig& c) { c.init_duration_s = 0.01; }},
      {"init_max_gyro_rad_s", [](od::LioConfig& c) { c.init_max_gyro_rad_s = 0; }},
      {"init_max_accel_std_m_s2", [](od::LioConfig& c) { c.init_max_accel_std_m_s2 = -0.1; }},
      {"floor_fraction", [](od::LioConfig& c) { c.floor_fraction = 0.9; }},
      {"min_range_m", [](od::LioConfig& c) { c.min_range_m = 70; }},
      {"max_range_m", [](od::LioConfig& c) { c.max_range_m = 1000; }},
      {"scan_voxel_m", [](od::LioConfig& c) { c.scan_voxel_m = 0.001; }},
      {"scan_voxel_m", [](od::LioConfig& c) { c.scan_voxel_m = 0.02; }},  // 60 m / 0.02 m: too many voxels
      {"max_scan_points", [](od::LioConfig& c) { c.max_scan_points = 5; }},
      {"map: .*voxel_m", [](od::LioConfig& c) { c.map.voxel_m = 0; }},
      {"map: .*max_points_per_voxel", [](od::LioConfig& c) { c.map.max_points_per_voxel = 0; }},
      {"map: .*min_point_spacing_m", [](od::LioConfig& c) { c.map.min_point_spacing_m = 1.0; }},
      {"map: .*radius_m", [](od::LioConfig& c) { c.map.radius_m = 0.1; }},
      {"map: .*search_voxels", [](od::LioConfig& c) { c.map.search_voxels = 9; }},
      {"max_iterations", [](od::LioConfig& c) { c.max_iterations = 0; }},
      {"neighbours", [](od::LioConfig& c) { c.neighbours = 2; }},
      {"neighbours", [](od::LioConfig& c) { c.neighbours = 9; }},
      {"max_neighbour_distance_m", [](od::LioConfig& c) { c.max_neighbour_distance_m = 0; }},
      {"plane_max_residual_m", [](od::LioConfig& c) { c.plane_max_residual_m = -1; }},
      {"point_sigma_m", [](od::LioConfig& c) { c.point_sigma_m = 0; }},
      {"min_matches", [](od::LioConfig& c) { c.min_matches = 5; }},
      {"max_imu_gap_s", [](od::LioConfig& c) { c.max_imu_gap_s = 0; }},
      {"zero_velocity_sigma_m_s", [](od::LioConfig& c) { c.zero_velocity_sigma_m_s = -1; }},
      {"still_max_gyro_rad_s", [](od::LioConfig& c) { c.still_max_gyro_rad_s = 0; }},
      {"still_max_accel_dev_m_s2", [](od::LioConfig& c) { c.still_max_accel_dev_m_s2 = NAN; }},
  };
  for (const Case& k : cases) {
    od::LioConfig c;
    k.spoil(c);
    const std::string e = error_of([&] { od::LioEstimator lio(c); });
    EXPECT_TRUE(contains_regex(e, std::string("field '") + k.field + "'") ||
                contains_regex(e, std::string(k.field) + "'"))
        << k.field << ": " << e;
  }
}

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("scenebot_odometry_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(OdometryConfig, YamlSetsFieldsAndErrorsNameFileLineAndField) {
  {
    const auto p =
        write_temp("good.yaml",
                   "odometry:\n  extrinsic: fixed\n  scan_voxel_m: 0.3\n  map_voxel_m: 1.0\n"
                   "  map_search_voxels: 27\n  level_floor: false\n  publish_propagated_every: 4\n  deskew: false\n");
    const auto c = od::odometry_config_from_yaml(scenebot::config::load_yaml_file(p)["odometry"], p.string());
    EXPECT_FALSE(c.waist_extrinsic);
    EXPECT_DOUBLE_EQ(c.lio.scan_voxel_m, 0.3);
    EXPECT_DOUBLE_EQ(c.lio.map.voxel_m, 1.0);
    EXPECT_EQ(c.lio.map.search_voxels, 27);
    EXPECT_FALSE(c.lio.level_floor);
    EXPECT_EQ(c.publish_propagated_every, 4);
    EXPECT_FALSE(c.lio.deskew);
    fs::remove(p);
  }
  struct Case {
    const char* yaml;
    const char* error;  // regex after "PATH:"
  };
  const Case cases[] = {
      {"odometry:\n  scan_voxel: 0.2\n", "2: unknown field 'odometry.scan_voxel'"},
      {"odometry:\n  max_iterations: many\n", "2: field 'odometry.max_iterations': expected an integer"},
      {"odometry:\n  extrinsic: head\n", "2: field 'odometry.extrinsic': must be 'waist' or 'fixed'"},
      {"odometry:\n  level_floor: 3\n", "2: field 'odometry.level_floor': expected true or false"},
      {"odometry:\n  publish_propagated_every: 0\n", "2: field 'odometry.publish_propagated_every': must be >= 1"},
      {"odometry:\n  scan_voxel_m: 0.2\n  map_radius_m: -3\n", "3: field 'odometry.map_radius_m': .*radius_m"},
      {"odometry:\n  max_range_m: 50\n  min_range_m: 60\n", "3: field 'odometry.min_range_m'"},
      {"odometry:\n  neighbours: [5]\n", "2: field 'odometry.neighbours': expected a scalar"},
      {"odometry: 3\n", "1: field 'odometry': expected a mapping"},
  };
  for (const Case& k : cases) {
    const auto p = write_temp("bad.yaml", k.yaml);
    const std::string e =
        error_of([&] { od::odometry_config_from_yaml(scenebot::config::load_yaml_file(p)["odometry"], p.string()); });
    EXPECT_TRUE(contains_regex(e, std::regex_replace(p.string(), std::regex("[.]"), "\\.") + ":" + k.error))
        << k.yaml << " -> " << e;
    fs::remove(p);
  }
}

// ------------------------------------------------------------------------------------------------
// the G1's sensor frames

TEST(G1Sensors, LidarAndImuMatchMujocoForWaistAngles) {
  auto m = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1_flat.xml"));
  auto d = scenebot::sim::make_data(m.get());
  const int pelvis = scenebot::sim::require_id(m.get(), mjOBJ_BODY, "pelvis");
  const int lidar = scenebot::sim::require_id(m.get(), mjOBJ_SITE, "lidar");
  const int imu = scenebot::sim::require_id(m.get(), mjOBJ_SITE, "imu_pelvis");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> yaw(-2.6, 2.6), tilt(-0.52, 0.52);
  double worst_pos = 0, worst_rot = 0;
  for (int i = 0; i < 200; ++i) {
    const double wy = i == 0 ? 0 : yaw(rng), wr = i == 0 ? 0 : tilt(rng), wp = i == 0 ? 0 : tilt(rng);
    for (int k = 0; k < 3; ++k) d->qpos[m->jnt_qposadr[od::kWaistYawMotor + 1 + k]] = (k == 0 ? wy : k == 1 ? wr : wp);
    mj_kinematics(m.get(), d.get());
    const auto pose_of = [&](const double* pos, const double* mat) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() = Vector3d(pos[0], pos[1], pos[2]);
      t.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(mat);
      return t;
    };
    const Eigen::Isometry3d pelvis_w = pose_of(d->xpos + 3 * pelvis, d->xmat + 9 * pelvis);
    const Eigen::Isometry3d lidar_p = pelvis_w.inverse() * pose_of(d->site_xpos + 3 * lidar, d->site_xmat + 9 * lidar);
    const Eigen::Isometry3d ours = od::g1_lidar_in_pelvis(wy, wr, wp);
    worst_pos = std::max(worst_pos, (ours.translation() - lidar_p.translation()).norm());
    worst_rot = std::max(worst_rot, Eigen::AngleAxisd(ours.linear().transpose() * lidar_p.linear()).angle());
    if (i == 0) {
      EXPECT_LT((od::g1_lidar_in_pelvis_default().matrix() - ours.matrix()).norm(), 1e-15);
      const Eigen::Isometry3d imu_p = pelvis_w.inverse() * pose_of(d->site_xpos + 3 * imu, d->site_xmat + 9 * imu);
      EXPECT_LT((od::g1_imu_in_pelvis().translation() - imu_p.translation()).norm(), 1e-9);
      EXPECT_LT(Eigen::AngleAxisd(imu_p.linear()).angle(), 1e-9);
    }
  }
  std::printf("LiDAR site vs MuJoCo over 200 waist poses: worst %.2g m, %.2g rad\n", worst_pos, worst_rot);
  EXPECT_LT(worst_pos, 1e-6);
  EXPECT_LT(worst_rot, 1e-5);
}

// ------------------------------------------------------------------------------------------------
// the voxel map

TEST(VoxelMap, NearestIsExactWithinOneVoxelOnTheFullBlock) {
  od::VoxelMapConfig c;
  c.voxel_m = 0.5;
  c.max_points_per_voxel = 1000;
  c.min_point_spacing_m = 0.0;
  c.search_voxels = 27;
  od::VoxelMap map(c);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3, 3);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3f p(u(rng), u(rng), 0.3f * u(rng));
    ASSERT_TRUE(map.insert(p));
    pts.push_back(p);
  }
  EXPECT_EQ(map.num_points(), pts.size());
  Eigen::Vector3f out[8];
  float d2[8];
  int checked = 0;
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3f x(u(rng), u(rng), 0.3f * u(rng));
    const float max_d = 0.5f;  // one voxel: the 3x3x3 block holds every point this close
    std::vector<float> brute;
    for (const auto& p : pts) {
      const float e = (p - x).squaredNorm();
      if (e < max_d * max_d) brute.push_back(e);
    }
    std::sort(brute.begin(), brute.end());
    const int n = map.nearest(x, 5, max_d, out, d2);
    ASSERT_EQ(n, std::min<int>(5, static_cast<int>(brute.size())));
    for (int i = 0; i < n; ++i) {
      ASSERT_FLOAT_EQ(d2[i], brute[static_cast<std::size_t>(i)]) << "query " << q << " rank " << i;
      ASSERT_FLOAT_EQ((out[i] - x).squaredNorm(), d2[i]);
    }
    checked += n;
  }
  EXPECT_GT(checked, 2000);
}

TEST(VoxelMap, StaysBoundedPerVoxelBySpacingAndByRadius) {
  od::VoxelMapConfig c;
  c.voxel_m = 0.5;
  c.max_points_per_voxel = 10;
  c.min_point_spacing_m = 0.1;
  c.radius_m = 5.0;
  od::VoxelMap map(c);
  // the same point twice, then a point within the spacing: one kept
  EXPECT_TRUE(map.insert({0.25f, 0.25f, 0.25f}));
  EXPECT_FALSE(map.insert({0.25f, 0.25f, 0.25f}));
  EXPECT_FALSE(map.insert({0.3f, 0.25f, 0.25f}));
  EXPECT_FALSE(map.insert({NAN, 0.f, 0.f}));
  EXPECT_EQ(map.num_points(), 1u);
  // a dense cloud over 20 m: at most 10 per voxel
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-10, 10);
  for (int i = 0; i < 200000; ++i) map.insert({u(rng), u(rng), 0.5f * u(rng) / 10});
  EXPECT_LE(map.num_points(), 10 * map.num_voxels());
  EXPECT_GT(map.num_points(), 8 * map.num_voxels());  // most voxels filled
  const std::size_t before = map.num_voxels();
  const std::size_t removed = map.trim(Vector3d(3, 0, 0));
  EXPECT_EQ(before - removed, map.num_voxels());
  // only points within the radius (plus half a voxel diagonal) remain: none are found beyond it
  Eigen::Vector3f out[8];
  float d2[8];
  const double reach = 5.0 + 0.5 * std::sqrt(3.0) * 0.5;
  int far_found = 0, near_found = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3f q(u(rng), u(rng), 0.f);
    const int n = map.nearest(q, 1, 0.3f, out, d2);
    if (n == 0) continue;
    ((out[0].cast<double>() - Vector3d(3, 0, 0)).norm() > reach ? far_found : near_found)++;
  }
  EXPECT_EQ(far_found, 0);
  EXPECT_GT(near_found, 100);
  map.clear();
  EXPECT_EQ(map.num_points(), 0u);
  EXPECT_EQ(map.num_voxels(), 0u);
}

// ------------------------------------------------------------------------------------------------
// the estimator: lifecycle and inputs

TEST(LioEstimator, StartsAfterTheImuAverageThenTracksAndResets) {
  WalkOptions o;
  o.duration_s = 1.5;
  o.stand_s = 100;  // stands still throughout
  WalkSequence seq(o);
  od::LioEstimator lio(od::LioConfig{});
  EXPECT_EQ(lio.status(), od::LioEstimator::Status::kInitializing);
  EXPECT_FALSE(lio.latest().has_value());
  std::size_t next_imu = 0;
  int outputs = 0;
  for (int k = 0; k < seq.num_scans(); ++k) {
    const od::LidarScan scan = seq.scan(k);
    const double t_end = scan.stamp_s + 0.1;
    while (next_imu < seq.imu().size() && seq.imu()[next_imu].t_s <= t_end + 1e-9) lio.add_imu(seq.imu()[next_imu++]);
    lio.add_scan(scan);
    const auto states = lio.process();
    outputs += static_cast<int>(states.size());
    // the IMU is averaged over init_duration_s (0.5 s) first: scans whose last point comes before
    // (scans 0-4: the last point is 0.1 s / 20000 before the next scan) are skipped
    if (t_end < 0.5 + 1e-9) {
      EXPECT_TRUE(states.empty()) << "scan " << k;
      EXPECT_EQ(lio.status(), od::LioEstimator::Status::kInitializing);
    }
  }
  EXPECT_EQ(lio.status(), od::LioEstimator::Status::kTracking);
  EXPECT_EQ(lio.counters().scans_skipped, 5u);
  EXPECT_EQ(outputs, seq.num_scans() - 5);
  EXPECT_EQ(lio.counters().floor_fit_failed, 0u);
  const auto latest = lio.latest();
  ASSERT_TRUE(latest.has_value());
  EXPECT_TRUE(latest->imu_propagated);
  // at rest, on the floor below the start: the start height is the pelvis's, within a centimetre
  const auto truth = seq.truth_in_odometry_world(latest->t_s);
  std::printf("standing: start height %.4f m (true %.4f), position error %.4f m\n", lio.start_height_m(),
              seq.start_height_m(), (latest->position_w - truth.pos_w).norm());
  EXPECT_NEAR(lio.start_height_m(), seq.start_height_m(), 0.01);
  EXPECT_LT((latest->position_w - truth.pos_w).norm(), 0.01);
  EXPECT_LT(latest->quat_w.angularDistance(truth.quat_w), 0.005);
  EXPECT_GT(lio.map().num_points(), 1000u);
  lio.reset();
  EXPECT_EQ(lio.status(), od::LioEstimator::Status::kInitializing);
  EXPECT_FALSE(lio.latest().has_value());
  EXPECT_EQ(lio.map().num_points(), 0u);
}

TEST(LioEstimator, DropsAndCountsBadImuSamples) {
  od::LioEstimator lio(od::LioConfig{});
  od::ImuSample s;
  s.accel_m_s2 = Vector3d(0, 0, 9.81);
  s.t_s = 1.0;
  lio.add_imu(s);
  lio.add_imu(s);  // not newer
  s.t_s = 0.5;
  lio.add_imu(s);  // older
  s.t_s = 1.005;
  s.gyro_rad_s.x() = NAN;
  lio.add_imu(s);  // not finite
  s.gyro_rad_s.x() = 0;
  s.t_s = 1.5;
  lio.add_imu(s);  // a 0.5 s gap
  EXPECT_EQ(lio.counters().imu_samples, 2u);
  EXPECT_EQ(lio.counters().imu_out_of_order, 3u);
  EXPECT_EQ(lio.counters().imu_gaps, 1u);
  // a scan the IMU does not cover yet waits in the queue
  od::LidarScan scan;
  scan.stamp_s = 1.45;
  scan.points.push_back({1, 0, 0, 0.09f});
  lio.add_scan(scan);
  EXPECT_TRUE(lio.process().empty());
  EXPECT_EQ(lio.counters().scans_received, 1u);
  EXPECT_EQ(lio.counters().scans_skipped, 0u);
}

// ------------------------------------------------------------------------------------------------
// accuracy: 30 s of walking with a step up onto a platform and down again

struct Errors {
  double pos_rms = 0, rot_rms = 0, vel_rms = 0, pos_max = 0, rot_max = 0;
  double height_err = 0;
  double platform_z_err_max = 0;  // while on the platform
  int samples = 0, propagated = 0;
  double prop_pos_rms = 0, prop_vel_rms = 0;
};

Errors run_walk(const WalkOptions& o, const od::LioConfig& config, od::LioCounters* counters = nullptr) {
  WalkSequence seq(o);
  od::LioEstimator lio(config);
  Errors e;
  double sp = 0, sr = 0, sv = 0, pp = 0, pv = 0;
  std::size_t next_imu = 0;
  for (int k = 0; k < seq.num_scans(); ++k) {
    od::LidarScan scan = seq.scan(k);
    const double t_end = scan.stamp_s + WalkSequence::kScanPeriod_s;
    // as on the wire: IMU samples up to the scan's end, then the scan
    while (next_imu < seq.imu().size() && seq.imu()[next_imu].t_s <= t_end + 1e-9) {
      lio.add_imu(seq.imu()[next_imu++]);
      if (const auto s = lio.latest()) {
        const auto t = seq.truth_in_odometry_world(s->t_s);
        pp += (s->position_w - t.pos_w).squaredNorm();
        pv += (s->lin_vel_w - t.lin_vel_w).squaredNorm();
        ++e.propagated;
      }
    }
    lio.add_scan(std::move(scan));
    for (const auto& s : lio.process()) {
      const auto t = seq.truth_in_odometry_world(s.t_s);
      const double dp = (s.position_w - t.pos_w).norm();
      const double dr = s.quat_w.angularDistance(t.quat_w);
      const double dv = (s.lin_vel_w - t.lin_vel_w).norm();
      sp += dp * dp;
      sr += dr * dr;
      sv += dv * dv;
      e.pos_max = std::max(e.pos_max, dp);
      e.rot_max = std::max(e.rot_max, dr);
      if (t.pos_w.z() > seq.start_height_m() + 0.5 * o.platform_m && o.platform_m > 0) {
        e.platform_z_err_max = std::max(e.platform_z_err_max, std::abs(s.position_w.z() - t.pos_w.z()));
      }
      ++e.samples;
    }
  }
  e.pos_rms = std::sqrt(sp / std::max(1, e.samples));
  e.rot_rms = std::sqrt(sr / std::max(1, e.samples));
  e.vel_rms = std::sqrt(sv / std::max(1, e.samples));
  e.prop_pos_rms = std::sqrt(pp / std::max(1, e.propagated));
  e.prop_vel_rms = std::sqrt(pv / std::max(1, e.propagated));
  e.height_err = lio.start_height_m() - seq.start_height_m();
  if (counters) *counters = lio.counters();
  return e;
}

void print(const char* name, const Errors& e) {
  std::printf(
      "%s: %d scan updates: RMS position %.4f m (max %.4f), orientation %.4f rad (max %.4f), velocity %.4f m/s; "
      "%d IMU-propagated: RMS position %.4f m, velocity %.4f m/s; start height error %+.4f m, "
      "on the platform |z error| <= %.4f m\n",
      name, e.samples, e.pos_rms, e.pos_max, e.rot_rms, e.rot_max, e.vel_rms, e.propagated, e.prop_pos_rms,
      e.prop_vel_rms, e.height_err, e.platform_z_err_max);
}

// The paper's figures (DESIGN.md): 0.032 m, 0.018 rad, 0.092 m/s.
TEST(LioEstimator, WalkOntoPlatformWithinPaperErrors) {
  od::LioCounters counters;
  const Errors e = run_walk(WalkOptions{}, od::LioConfig{}, &counters);
  print("walk onto a platform, 30 s", e);
  std::printf(
      "scans: %llu registered, %llu unmatched, %llu skipped; last scan %d points, %d used, %d matched, %d iterations\n",
      static_cast<unsigned long long>(counters.scans_registered),
      static_cast<unsigned long long>(counters.scans_unmatched),
      static_cast<unsigned long long>(counters.scans_skipped), counters.last_points, counters.last_downsampled,
      counters.last_matched, counters.last_iterations);
  EXPECT_GE(e.samples, 290);  // 300 scans less the IMU average at the start
  EXPECT_EQ(counters.scans_unmatched, 0u);
  EXPECT_LE(e.pos_rms, 0.032);
  EXPECT_LE(e.rot_rms, 0.018);
  EXPECT_LE(e.vel_rms, 0.092);
  EXPECT_LE(e.prop_pos_rms, 0.032);
  EXPECT_LE(e.prop_vel_rms, 0.092);
  EXPECT_LT(std::abs(e.height_err), 0.01);
  EXPECT_LT(e.platform_z_err_max, 0.032);
}

// The same walk with the LiDAR's pose taken at the default waist pose: the waist's counter-rotation
// and lean (0.05 rad) then turn every scan. What measuring the waist buys.
TEST(LioEstimator, FixedExtrinsicCostsOrientation) {
  WalkOptions o;
  o.duration_s = 15;
  const Errors waist = run_walk(o, od::LioConfig{});
  // the same sequence, but every sample's extrinsic replaced by the default pose's
  WalkSequence seq(o);
  od::LioEstimator lio(od::LioConfig{});
  double sr = 0;
  int n = 0;
  std::size_t next_imu = 0;
  for (int k = 0; k < seq.num_scans(); ++k) {
    od::LidarScan scan = seq.scan(k);
    const double t_end = scan.stamp_s + WalkSequence::kScanPeriod_s;
    while (next_imu < seq.imu().size() && seq.imu()[next_imu].t_s <= t_end + 1e-9) {
      od::ImuSample s = seq.imu()[next_imu++];
      s.lidar_in_pelvis = od::g1_lidar_in_pelvis_default();
      lio.add_imu(s);
    }
    lio.add_scan(std::move(scan));
    for (const auto& s : lio.process()) {
      sr += std::pow(s.quat_w.angularDistance(seq.truth_in_odometry_world(s.t_s).quat_w), 2);
      ++n;
    }
  }
  const double fixed_rot_rms = std::sqrt(sr / std::max(1, n));
  std::printf("15 s walk: orientation RMS %.4f rad with the waist's extrinsic, %.4f rad with the fixed one\n",
              waist.rot_rms, fixed_rot_rms);
  EXPECT_GT(n, 140);
  EXPECT_GT(fixed_rot_rms, 2 * waist.rot_rms);
}

// scenebot-sim holds the LiDAR's pose for a whole scan (docs/SIM_SERVICE.md). For such scans
// `deskew: false` is right; for scans taken in motion (a real LiDAR) deskewing is. Each the other
// way round is measurably wrong.
TEST(LioEstimator, DeskewMatchesHowTheScanWasTaken) {
  WalkOptions moving;
  moving.duration_s = 15;
  WalkOptions held = moving;
  held.hold_pose_per_scan = true;
  od::LioConfig on, off;
  off.deskew = false;
  const Errors held_off = run_walk(held, off), held_on = run_walk(held, on);
  const Errors moving_on = run_walk(moving, on), moving_off = run_walk(moving, off);
  print("15 s walk, pose held per scan, deskew off", held_off);
  print("15 s walk, pose held per scan, deskew on ", held_on);
  print("15 s walk, moving scans,      deskew on ", moving_on);
  print("15 s walk, moving scans,      deskew off", moving_off);
  for (const Errors* e : {&held_off, &moving_on}) {
    EXPECT_LE(e->pos_rms, 0.032);
    EXPECT_LE(e->rot_rms, 0.018);
    EXPECT_LE(e->vel_rms, 0.092);
  }
  EXPECT_GT(held_on.pos_rms + held_on.rot_rms, 1.5 * (held_off.pos_rms + held_off.rot_rms));
  EXPECT_GT(moving_off.pos_rms + moving_off.rot_rms, 1.5 * (moving_on.pos_rms + moving_on.rot_rms));
}

// The sim's own sensor stream, in process (no DDS): SimRobot held by the elastic band, limp, in the
// yard and on the flat floor; rt/lowstate's IMU and waist angles every step, the LiDAR as scenebot-sim casts it (pose
// held per scan, so deskew off) every 20 steps. The limp torso falls for the first ~1.2 s: the start waits until the
// IMU is still. Errors against the sim's ground truth.
struct SimRun {
  int updates = 0, still_updates = 0;
  double start_t_s = -1, pos_rms = 0, rot_rms = 0, pos_last = 0;
};

SimRun run_sim_robot(const std::string& scene, double seconds, od::LioConfig config = {}) {
  scenebot::sim::SimRobotOptions so;
  so.band.enabled = true;
  scenebot::sim::SimRobot robot(scene, so);
  const int site = scenebot::sim::require_id(robot.model(), mjOBJ_SITE, "lidar");
  scenebot::sim::RayCaster caster(robot.model(), scenebot::sim::require_id(robot.model(), mjOBJ_BODY, "pelvis"));
  const scenebot::sim::LivoxPattern pattern;
  config.deskew = false;
  od::LioEstimator lio(config);
  SimRun run;
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  double sp = 0, sr = 0;
  for (int step = 1; robot.time_s() < seconds; ++step) {
    robot.step();
    const auto s = robot.low_state();
    od::ImuSample imu;
    imu.t_s = s.tick * 1e-3;
    for (int k = 0; k < 3; ++k) {
      imu.gyro_rad_s[k] = s.imu_state.gyroscope[static_cast<std::size_t>(k)];
      imu.accel_m_s2[k] = s.imu_state.accelerometer[static_cast<std::size_t>(k)];
    }
    imu.lidar_in_pelvis =
        od::g1_lidar_in_pelvis(s.motor_state[od::kWaistYawMotor].q, s.motor_state[od::kWaistRollMotor].q,
                               s.motor_state[od::kWaistPitchMotor].q);
    lio.add_imu(imu);
    if (step % 20 == 0) {
      caster.update(robot.data());
      const auto points =
          pattern.scan(caster, robot.data()->site_xpos + 3 * site, robot.data()->site_xmat + 9 * site, robot.time_s());
      od::LidarScan scan;
      scan.stamp_s = static_cast<double>(std::llround(robot.time_s() * 1e9)) * 1e-9;
      for (const auto& p : points) scan.points.push_back({p.x, p.y, p.z, p.offset_time_s});
      lio.add_scan(std::move(scan));
    }
    for (const auto& st : lio.process()) {
      const auto g = robot.ground_truth();
      const Eigen::Quaterniond q(g.root_quat_wxyz[0], g.root_quat_wxyz[1], g.root_quat_wxyz[2], g.root_quat_wxyz[3]);
      if (run.start_t_s < 0) {
        run.start_t_s = st.t_s;
        const Eigen::Matrix3d r = q.toRotationMatrix();
        world = Eigen::Translation3d(g.root_pos_w[0], g.root_pos_w[1], 0) *
                Eigen::AngleAxisd(std::atan2(r(1, 0), r(0, 0)), Vector3d::UnitZ());
      }
      const Vector3d p = world.inverse() * Vector3d(g.root_pos_w[0], g.root_pos_w[1], g.root_pos_w[2]);
      const Eigen::Quaterniond qo(world.linear().transpose() * q.toRotationMatrix());
      run.pos_last = (st.position_w - p).norm();
      sp += run.pos_last * run.pos_last;
      sr += std::pow(st.quat_w.angularDistance(qo), 2);
      ++run.updates;
    }
  }
  run.pos_rms = std::sqrt(sp / std::max(1, run.updates));
  run.rot_rms = std::sqrt(sr / std::max(1, run.updates));
  run.still_updates = static_cast<int>(lio.counters().zero_velocity_updates);
  return run;
}

TEST(LioEstimator, TracksSimRobotOnTheBandFromItsOwnSensors) {
  WalkOptions yard;
  yard.platform_m = 0;
  const std::string dir = WalkSequence::write_scene_dir(yard);
  const SimRun run = run_sim_robot(dir + "/scene.xml", 8.0);
  fs::remove_all(dir);
  std::printf(
      "SimRobot on the band in the yard: started at t %.3f s, %d updates, RMS position %.4f m, "
      "orientation %.4f rad, last %.4f m\n",
      run.start_t_s, run.updates, run.pos_rms, run.rot_rms, run.pos_last);
  EXPECT_GT(run.start_t_s, 1.0);  // not while the torso falls
  EXPECT_LT(run.start_t_s, 3.0);
  EXPECT_GE(run.updates, 50);
  EXPECT_LT(run.pos_rms, 0.01);
  EXPECT_LT(run.rot_rms, 0.005);
  // On the flat floor the LiDAR sees only z, roll and pitch: x, y and yaw are the IMU's, and the
  // band's accelerometer is not consistent with the motion. The zero-velocity update holds it;
  // without it the pelvis drifts 0.7 m in 6 s.
  const SimRun flat = run_sim_robot(scenebot::robot::g1::asset_path("g1_flat.xml"), 8.0);
  od::LioConfig no_zupt;
  no_zupt.zero_velocity_sigma_m_s = 0;
  const SimRun flat_no_zupt = run_sim_robot(scenebot::robot::g1::asset_path("g1_flat.xml"), 8.0, no_zupt);
  std::printf(
      "SimRobot on the band on the flat floor: started at t %.3f s, %d updates (%d still), RMS position "
      "%.4f m, orientation %.4f rad, last %.4f m; without the zero-velocity update RMS %.4f m, last %.4f m\n",
      flat.start_t_s, flat.updates, flat.still_updates, flat.pos_rms, flat.rot_rms, flat.pos_last, flat_no_zupt.pos_rms,
      flat_no_zupt.pos_last);
  EXPECT_GE(flat.still_updates, 40);
  EXPECT_LT(flat.pos_rms, 0.01);
  EXPECT_LT(flat.rot_rms, 0.005);
  EXPECT_GT(flat_no_zupt.pos_last, 0.1);
}

}  // namespace
