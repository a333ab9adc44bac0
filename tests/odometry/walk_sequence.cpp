#include "walk_sequence.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "scenebot/odometry/g1_sensors.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::odometry::testing {
namespace {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
// the walk: an ellipse around (kCx, kCy), counter-clockwise from its leftmost point
constexpr double kCx = 1.0, kCy = 0.5, kA = 3.5, kB = 2.0;
constexpr double kOmega = 0.22;    // rad/s of the ellipse's parameter: 0.44 .. 0.77 m/s
constexpr double kStepHz = 1.8;    // steps per second (bob at this, sway and waist at half)
constexpr double kRampS = 1.5;     // from standing to walking
constexpr double kPlatformTheta = 1.5 * kPi;  // the platform's middle, on the ellipse's lower side
constexpr double kPlatformHalf = 0.36;        // step up / down this far before / after it (rad)
constexpr double kStepTheta = 0.12;           // a step up or down takes this much of the path (0.42 m)

// C2 step 0 -> 1 over u in [0, 1] and its integral
double smootherstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (u * (6 * u - 15) + 10);
}
double smootherstep_integral(double u) {  // of smootherstep over [0, u], u >= 0
  if (u >= 1) return 0.5 + (u - 1);
  if (u <= 0) return 0.0;
  return u * u * u * u * (u * (u - 3) + 2.5);
}

Vector3d so3_log(const Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

std::string WalkSequence::scene_xml(const WalkOptions& o) {
  std::ostringstream x;
  x << "<mujoco model=\"scenebot_odometry_yard\">\n  <include file=\"g1.xml\"/>\n  <worldbody>\n"
    << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/>\n";
  if (o.platform_m > 0) {
    // under the walk's lower side: stepped onto at x = kCx - 1.1, off at kCx + 1.35
    const double x0 = kCx - 1.1, x1 = kCx + 1.35, y = kCy - kB;
    x << "    <geom name=\"platform\" type=\"box\" pos=\"" << num(0.5 * (x0 + x1)) << ' ' << num(y) << ' '
      << num(0.5 * o.platform_m) << "\" size=\"" << num(0.5 * (x1 - x0)) << " 0.6 " << num(0.5 * o.platform_m)
      << "\"/>\n";
  }
  // buildings, a wall, pillars and low boxes around the walk, 2 to 15 m away
  struct Box {
    double x, y, z, sx, sy, sz, yaw_deg;
  };
  const Box boxes[] = {
      {10.0, 6.0, 2.5, 2.0, 3.0, 2.5, 10},  {-9.0, 7.0, 1.5, 3.0, 1.5, 1.5, -20}, {-8.0, -8.0, 3.0, 2.0, 2.0, 3.0, 35},
      {9.0, -7.0, 2.0, 1.5, 3.0, 2.0, 0},   {0.0, 10.0, 1.5, 6.0, 0.2, 1.5, 5},   {-12.0, -1.0, 1.0, 0.3, 4.0, 1.0, 0},
      {3.0, 5.2, 0.4, 0.6, 0.4, 0.4, 30},   {-1.5, -4.8, 0.3, 0.5, 0.5, 0.3, 0},   {6.8, 1.0, 0.6, 0.4, 1.0, 0.6, -15},
      {-5.8, 0.2, 0.5, 0.5, 0.8, 0.5, 45},  {2.0, -9.0, 2.0, 3.0, 0.5, 2.0, -8},
  };
  for (const Box& b : boxes) {
    x << "    <geom type=\"box\" pos=\"" << num(b.x) << ' ' << num(b.y) << ' ' << num(b.z) << "\" size=\"" << num(b.sx)
      << ' ' << num(b.sy) << ' ' << num(b.sz) << "\" euler=\"0 0 " << num(b.yaw_deg * kPi / 180) << "\"/>\n";
  }
  const double pillars[][2] = {{5.2, 4.4}, {-5.5, 3.6}, {6.5, -3.4}, {-4.6, -4.0}, {1.0, 5.6}, {-1.0, 4.6}, {4.0, -4.6}};
  for (const auto& p : pillars) {
    x << "    <geom type=\"cylinder\" pos=\"" << num(p[0]) << ' ' << num(p[1]) << " 1.5\" size=\"0.3 1.5\"/>\n";
  }
  if (o.enclosed) {
    x << "    <geom type=\"box\" pos=\"16.2 0 3\" size=\"0.2 14.4 3\"/>\n"
      << "    <geom type=\"box\" pos=\"-16.2 0 3\" size=\"0.2 14.4 3\"/>\n"
      << "    <geom type=\"box\" pos=\"0 14.2 3\" size=\"16.4 0.2 3\"/>\n"
      << "    <geom type=\"box\" pos=\"0 -14.2 3\" size=\"16.4 0.2 3\"/>\n"
      << "    <geom type=\"box\" pos=\"0 0 6.1\" size=\"16.4 14.4 0.1\"/>\n";
  }
  x << "  </worldbody>\n</mujoco>\n";
  return x.str();
}

std::string WalkSequence::write_scene_dir(const WalkOptions& options) {
  // MJCF includes are relative to the including file: the scene beside a copy of g1.xml
  static int count = 0;
  const fs::path dir =
      fs::temp_directory_path() / ("scenebot_odometry_yard_" + std::to_string(::getpid()) + "_" + std::to_string(count++));
  fs::create_directories(dir);
  fs::copy_file(robot::g1::asset_path("g1.xml"), dir / "g1.xml", fs::copy_options::overwrite_existing);
  std::ofstream(dir / "scene.xml") << scene_xml(options);
  return dir.string();
}

WalkSequence::WalkSequence(WalkOptions options) : options_(options) {
  const fs::path dir = write_scene_dir(options_);
  try {
    model_ = sim::load_model((dir / "scene.xml").string());
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);
  data_ = sim::make_data(model_.get(), "default");
  lidar_site_ = sim::require_id(model_.get(), mjOBJ_SITE, "lidar");
  const int imu_site = sim::require_id(model_.get(), mjOBJ_SITE, "imu_pelvis");
  const int pelvis = sim::require_id(model_.get(), mjOBJ_BODY, "pelvis");
  if (model_->site_bodyid[imu_site] != pelvis) throw std::runtime_error("imu_pelvis is not on the pelvis");
  const double* sp = model_->site_pos + 3 * imu_site;
  const double* sq = model_->site_quat + 4 * imu_site;
  imu_pos_p_ = Vector3d(sp[0], sp[1], sp[2]);
  imu_rot_p_ = Eigen::Quaterniond(sq[0], sq[1], sq[2], sq[3]).normalized().toRotationMatrix();

  set_kinematics(pose(0));
  caster_ = std::make_unique<sim::RayCaster>(model_.get(), pelvis);
  caster_->update(data_.get());  // the scene is static: once

  const Pose p0 = pose(0);
  const double yaw0 = std::atan2(p0.rot(1, 0), p0.rot(0, 0));
  odom_in_sim_ = Eigen::Isometry3d::Identity();
  odom_in_sim_.translate(Vector3d(p0.pos.x(), p0.pos.y(), 0.0));
  odom_in_sim_.rotate(Eigen::AngleAxisd(yaw0, Vector3d::UnitZ()));

  // the IMU: derivatives of the IMU site's trajectory, the sim's noise model, float on the wire
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> gyro_bias(-0.005, 0.005), acc_bias(-0.05, 0.05);
  std::normal_distribution<double> gyro_noise(0.0, 0.0035), acc_noise(0.0, 0.02);
  Vector3d bg = Vector3d::Zero(), ba = Vector3d::Zero();
  if (options_.imu_noise) {
    for (int k = 0; k < 3; ++k) bg[k] = gyro_bias(rng);
    for (int k = 0; k < 3; ++k) ba[k] = acc_bias(rng);
  }
  const double h = 1e-3;
  const Vector3d g_w(0, 0, -9.81);
  const auto imu_at = [&](double t, Vector3d& pos, Matrix3d& rot) {
    const Pose p = pose(t);
    rot = p.rot * imu_rot_p_;
    pos = p.pos + p.rot * imu_pos_p_;
    return p;
  };
  const int n = static_cast<int>(std::floor(options_.duration_s / kImuDt_s + 1e-9)) + 1;
  imu_.reserve(static_cast<std::size_t>(n));
  waist_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i * kImuDt_s;
    Vector3d pm, p, pp;
    Matrix3d rm, r, rp;
    imu_at(t - h, pm, rm);
    const Pose now = imu_at(t, p, r);
    imu_at(t + h, pp, rp);
    const Vector3d acc_w = (pp - 2 * p + pm) / (h * h);
    Vector3d gyro = so3_log(rm.transpose() * rp) / (2 * h);
    Vector3d acc = r.transpose() * (acc_w - g_w);
    if (options_.imu_noise) {
      for (int k = 0; k < 3; ++k) {
        gyro[k] += bg[k] + gyro_noise(rng);
        acc[k] += ba[k] + acc_noise(rng);
      }
    }
    ImuSample s;
    s.t_s = t;
    s.gyro_rad_s = gyro.cast<float>().cast<double>();
    s.accel_m_s2 = acc.cast<float>().cast<double>();
    // LowState carries the joint angles as float too
    const auto f = [](double v) { return static_cast<double>(static_cast<float>(v)); };
    s.lidar_in_pelvis = g1_lidar_in_pelvis(f(now.waist[0]), f(now.waist[1]), f(now.waist[2]));
    imu_.push_back(s);
    waist_.push_back(now.waist);
  }
}

WalkSequence::Pose WalkSequence::pose(double t) const {
  const double w = smootherstep((t - options_.stand_s) / kRampS);  // 0 standing .. 1 walking
  const double theta = kPi + kOmega * kRampS * smootherstep_integral((t - options_.stand_s) / kRampS);
  const double step = 2 * kPi * kStepHz * t;  // one bob per step
  const double stride = 0.5 * step;           // one sway per two steps
  const double path_heading = std::atan2(kB * std::cos(theta), -kA * std::sin(theta));
  const Eigen::Vector2d left(-std::sin(path_heading), std::cos(path_heading));
  const Eigen::Vector2d xy = Eigen::Vector2d(kCx + kA * std::cos(theta), kCy + kB * std::sin(theta)) +
                             w * 0.025 * std::sin(stride + 0.4) * left;
  const double platform = options_.platform_m * (smootherstep((theta - (kPlatformTheta - kPlatformHalf)) / kStepTheta) -
                                                 smootherstep((theta - (kPlatformTheta + kPlatformHalf)) / kStepTheta));
  const double z = 0.78 - 0.02 * w + w * 0.015 * std::sin(step) + platform;
  const double yaw = path_heading + w * 0.05 * std::sin(stride);
  const double pitch = 0.02 + w * (0.03 + 0.02 * std::sin(step + 0.5));
  const double roll = 0.01 + w * 0.035 * std::sin(stride + 0.3);
  Pose p;
  p.pos = Vector3d(xy.x(), xy.y(), z);
  p.rot = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
           Eigen::AngleAxisd(roll, Vector3d::UnitX()))
              .toRotationMatrix();
  p.waist = {-w * 0.12 * std::sin(stride), w * 0.03 * std::sin(stride + 1.0), 0.05 + w * 0.03 * std::sin(step)};
  return p;
}

void WalkSequence::set_kinematics(const Pose& p) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const Eigen::Quaterniond q(p.rot);
  for (int k = 0; k < m->nq; ++k) d->qpos[k] = m->nkey > 0 ? m->key_qpos[k] : m->qpos0[k];
  d->qpos[0] = p.pos.x();
  d->qpos[1] = p.pos.y();
  d->qpos[2] = p.pos.z();
  d->qpos[3] = q.w();
  d->qpos[4] = q.x();
  d->qpos[5] = q.y();
  d->qpos[6] = q.z();
  for (int k = 0; k < 3; ++k) d->qpos[m->jnt_qposadr[kWaistYawMotor + 1 + k]] = p.waist[static_cast<std::size_t>(k)];
  mj_kinematics(m, d);
}

Eigen::Isometry3d WalkSequence::lidar_pose_w(double t_s) {
  set_kinematics(pose(t_s));
  const double* x = data_->site_xpos + 3 * lidar_site_;
  const double* r = data_->site_xmat + 9 * lidar_site_;
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = Vector3d(x[0], x[1], x[2]);
  out.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
  return out;
}

int WalkSequence::num_scans() const {
  return static_cast<int>(std::floor((options_.duration_s - kScanPeriod_s) / kScanPeriod_s + 1e-9)) + 1;
}

LidarScan WalkSequence::scan(int k) {
  sim::LivoxConfig lc;
  lc.points_per_scan = options_.points_per_scan;
  if (pattern_.config().points_per_scan != lc.points_per_scan) pattern_ = sim::LivoxPattern(lc);
  std::vector<double> dirs;
  std::vector<float> offsets;
  pattern_.directions(k, dirs, offsets);
  const double t0 = k * kScanPeriod_s;
  // the sensor's pose every 5 ms through the scan, blended per point
  constexpr int kSub = 20;
  std::vector<Eigen::Isometry3d> sub(kSub + 1);
  for (int j = 0; j <= kSub; ++j) {
    sub[static_cast<std::size_t>(j)] = lidar_pose_w(options_.hold_pose_per_scan ? t0 : t0 + j * kScanPeriod_s / kSub);
  }
  const int n = static_cast<int>(offsets.size());
  std::vector<double> origins(3 * static_cast<std::size_t>(n)), world(3 * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double u = offsets[static_cast<std::size_t>(i)] / (kScanPeriod_s / kSub);
    const int j = std::clamp(static_cast<int>(std::floor(u)), 0, kSub - 1);
    const double f = u - j;
    const auto& a = sub[static_cast<std::size_t>(j)];
    const auto& b = sub[static_cast<std::size_t>(j + 1)];
    const Vector3d pos = (1 - f) * a.translation() + f * b.translation();
    const Matrix3d rot = Eigen::Quaterniond(a.linear()).slerp(f, Eigen::Quaterniond(b.linear())).toRotationMatrix();
    const Vector3d d = rot * Eigen::Map<const Vector3d>(&dirs[3 * static_cast<std::size_t>(i)]);
    for (int c = 0; c < 3; ++c) {
      origins[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(c)] = pos[c];
      world[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(c)] = d[c];
    }
  }
  std::vector<double> dist(static_cast<std::size_t>(n));
  caster_->cast_batch(origins.data(), world.data(), n, dist.data(), nullptr);
  std::mt19937_64 rng(options_.seed * 1000003 + static_cast<std::uint64_t>(k));
  std::normal_distribution<double> noise(0.0, options_.range_noise_m > 0 ? options_.range_noise_m : 1.0);
  LidarScan out;
  out.stamp_s = t0;
  out.points.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double r = dist[static_cast<std::size_t>(i)];
    if (r < 0 || r < lc.min_range_m || r > lc.max_range_m) continue;
    const double rn = r + (options_.range_noise_m > 0 ? noise(rng) : 0.0);
    const double* d = &dirs[3 * static_cast<std::size_t>(i)];
    out.points.push_back({static_cast<float>(d[0] * rn), static_cast<float>(d[1] * rn), static_cast<float>(d[2] * rn),
                          offsets[static_cast<std::size_t>(i)]});
  }
  return out;
}

Truth WalkSequence::truth(double t_s) const {
  const double h = 1e-4;
  const Pose p = pose(t_s), pm = pose(t_s - h), pp = pose(t_s + h);
  Truth out;
  out.t_s = t_s;
  out.pos_w = p.pos;
  out.quat_w = Eigen::Quaterniond(p.rot);
  out.lin_vel_w = (pp.pos - pm.pos) / (2 * h);
  out.ang_vel_b = so3_log(pm.rot.transpose() * pp.rot) / (2 * h);
  return out;
}

Truth WalkSequence::truth_in_odometry_world(double t_s) const {
  Truth t = truth(t_s);
  const Eigen::Isometry3d inv = odom_in_sim_.inverse();
  t.pos_w = inv * t.pos_w;
  t.quat_w = Eigen::Quaterniond(inv.linear() * t.quat_w.toRotationMatrix());
  t.lin_vel_w = inv.linear() * t.lin_vel_w;
  return t;
}

double WalkSequence::start_height_m() const { return pose(0).pos.z(); }

}  // namespace scenebot::odometry::testing
