// LioEstimator: the IMU propagation, the start, the deskew, the iterated point-to-plane update and
// the map update, in that order in this file (docs/ODOMETRY.md has the equations).
#include "scenebot/odometry/lio_estimator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace scenebot::odometry {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("LioConfig: field '" + field + "' " + why);
}

bool positive(double v) { return std::isfinite(v) && v > 0; }

using StageClock = std::chrono::steady_clock;
double ms_between(StageClock::time_point a, StageClock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

Matrix3d skew(const Vector3d& w) {
  Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

Matrix3d so3_exp(const Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Vector3d so3_log(const Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Matrix3d orthonormalized(const Matrix3d& r) { return Eigen::Quaterniond(r).normalized().toRotationMatrix(); }

// ZYX yaw removed: the rotation with the same roll and pitch and zero yaw.
Matrix3d without_yaw(const Matrix3d& r) {
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return Eigen::AngleAxisd(-yaw, Vector3d::UnitZ()).toRotationMatrix() * r;
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double f) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(a.linear()).slerp(f, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  out.translation() = (1 - f) * a.translation() + f * b.translation();
  return out;
}

// Least-squares plane through points: unit normal n and offset d (n . x + d = 0), and the largest
// distance of a point from it.
struct PlaneFit {
  Vector3d normal;
  double offset;
  double max_residual;
};

template <class Points>
PlaneFit fit_plane(const Points& pts, int n) {
  Vector3d c = Vector3d::Zero();
  for (int i = 0; i < n; ++i) c += pts[i].template cast<double>();
  c /= n;
  Matrix3d cov = Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Vector3d d = pts[i].template cast<double>() - c;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig;
  eig.computeDirect(cov);
  const Vector3d normal = eig.eigenvectors().col(0);  // the smallest spread
  PlaneFit fit{normal, -normal.dot(c), 0.0};
  for (int i = 0; i < n; ++i) {
    fit.max_residual = std::max(fit.max_residual, std::abs(normal.dot(pts[i].template cast<double>()) + fit.offset));
  }
  return fit;
}

}  // namespace

const char* to_string(LioEstimator::Status status) {
  return status == LioEstimator::Status::kTracking ? "tracking" : "initializing";
}

void LioConfig::validate() const {
  const Matrix3d r = imu_in_pelvis.linear();
  if (!imu_in_pelvis.matrix().allFinite() || (r.transpose() * r - Matrix3d::Identity()).norm() > 1e-6) {
    bad("imu_in_pelvis", "must be a finite rigid transform");
  }
  if (!(gravity_m_s2 > 1 && gravity_m_s2 < 20)) bad("gravity_m_s2", "must be in (1, 20) m/s^2");
  if (!positive(gyro_noise_rad_s_per_sqrt_hz)) bad("gyro_noise_rad_s_per_sqrt_hz", "must be > 0");
  if (!positive(accel_noise_m_s2_per_sqrt_hz)) bad("accel_noise_m_s2_per_sqrt_hz", "must be > 0");
  if (!positive(gyro_bias_walk_rad_s2_per_sqrt_hz)) bad("gyro_bias_walk_rad_s2_per_sqrt_hz", "must be > 0");
  if (!positive(accel_bias_walk_m_s3_per_sqrt_hz)) bad("accel_bias_walk_m_s3_per_sqrt_hz", "must be > 0");
  if (!(init_duration_s >= 0.05 && init_duration_s <= 30)) bad("init_duration_s", "must be in [0.05, 30] s");
  if (!positive(init_max_gyro_rad_s)) bad("init_max_gyro_rad_s", "must be > 0");
  if (!positive(init_max_accel_std_m_s2)) bad("init_max_accel_std_m_s2", "must be > 0");
  if (!(floor_fraction > 0 && floor_fraction <= 0.5)) bad("floor_fraction", "must be in (0, 0.5]");
  if (!(min_range_m >= 0 && min_range_m < max_range_m)) bad("min_range_m", "must be in [0, max_range_m)");
  if (!(max_range_m > 0 && max_range_m <= 500)) bad("max_range_m", "must be in (0, 500] m");
  if (!(scan_voxel_m >= 0.02 && scan_voxel_m <= 5)) bad("scan_voxel_m", "must be in [0.02, 5] m");
  if (max_range_m / scan_voxel_m >= 2000) bad("scan_voxel_m", "must be larger than max_range_m / 2000");
  if (max_scan_points < 10) bad("max_scan_points", "must be >= 10");
  try {
    map.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("LioConfig: map: ") + e.what());
  }
  if (max_iterations < 1 || max_iterations > 50) bad("max_iterations", "must be in [1, 50]");
  if (neighbours < 3 || neighbours > VoxelMap::kMaxK) {
    bad("neighbours", "must be in [3, " + std::to_string(VoxelMap::kMaxK) + "]");
  }
  if (!positive(max_neighbour_distance_m)) bad("max_neighbour_distance_m", "must be > 0");
  if (!positive(plane_max_residual_m)) bad("plane_max_residual_m", "must be > 0");
  if (!positive(point_sigma_m)) bad("point_sigma_m", "must be > 0");
  if (min_matches < 6) bad("min_matches", "must be >= 6 (six degrees of freedom)");
  if (!(zero_velocity_sigma_m_s >= 0 && std::isfinite(zero_velocity_sigma_m_s))) {
    bad("zero_velocity_sigma_m_s", "must be >= 0 (0: off)");
  }
  if (!positive(still_max_gyro_rad_s)) bad("still_max_gyro_rad_s", "must be > 0");
  if (!positive(still_max_accel_dev_m_s2)) bad("still_max_accel_dev_m_s2", "must be > 0");
  if (!positive(max_imu_gap_s)) bad("max_imu_gap_s", "must be > 0");
  if (!(clock_jump_s > max_imu_gap_s && std::isfinite(clock_jump_s))) bad("clock_jump_s", "must be > max_imu_gap_s");
}

LioEstimator::LioEstimator(LioConfig config)
    : config_((config.validate(), std::move(config))),
      pelvis_in_imu_(config_.imu_in_pelvis.inverse()),
      gravity_w_(0, 0, -config_.gravity_m_s2),
      map_(config_.map) {}

void LioEstimator::reset() {
  status_ = Status::kInitializing;
  map_.clear();
  filter_ = NavState{};
  head_ = NavState{};
  start_height_m_ = 0;
}

// ---------------------------------------------------------------------------------------------
// IMU propagation

void LioEstimator::step(NavState& s, const ImuSample& a, const ImuSample& b, double dt, bool with_cov) const {
  if (dt <= 0) return;
  // the interval's reading: the mean of the samples that bound it (as FAST-LIO)
  const Vector3d w = 0.5 * (a.gyro_rad_s + b.gyro_rad_s) - s.bg;
  const Vector3d f = 0.5 * (a.accel_m_s2 + b.accel_m_s2) - s.ba;
  const Vector3d acc_w = s.rot * f + gravity_w_;
  if (with_cov) {
    Cov F = Cov::Identity();
    F.block<3, 3>(0, 0) = so3_exp(-w * dt);
    F.block<3, 3>(0, 9) = -Matrix3d::Identity() * dt;
    F.block<3, 3>(3, 6) = Matrix3d::Identity() * dt;
    F.block<3, 3>(6, 0) = -s.rot * skew(f) * dt;
    F.block<3, 3>(6, 12) = -s.rot * dt;
    Cov Q = Cov::Zero();
    const auto sq = [](double v) { return v * v; };
    Q.block<3, 3>(0, 0).diagonal().setConstant(sq(config_.gyro_noise_rad_s_per_sqrt_hz) * dt);
    Q.block<3, 3>(6, 6).diagonal().setConstant(sq(config_.accel_noise_m_s2_per_sqrt_hz) * dt);
    Q.block<3, 3>(9, 9).diagonal().setConstant(sq(config_.gyro_bias_walk_rad_s2_per_sqrt_hz) * dt);
    Q.block<3, 3>(12, 12).diagonal().setConstant(sq(config_.accel_bias_walk_m_s3_per_sqrt_hz) * dt);
    s.cov = F * s.cov * F.transpose() + Q;
  }
  s.pos += s.vel * dt + 0.5 * acc_w * dt * dt;
  s.vel += acc_w * dt;
  s.rot = s.rot * so3_exp(w * dt);
}

Eigen::Isometry3d LioEstimator::lidar_in_imu_at(const NavState& s, double t_s) const {
  const std::size_t i = std::min(s.cursor, imu_.size() - 1);
  const ImuSample& a = imu_[i];
  if (i + 1 >= imu_.size() || t_s <= a.t_s) return pelvis_in_imu_ * a.lidar_in_pelvis;
  const ImuSample& b = imu_[i + 1];
  const double f = std::clamp((t_s - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0);
  return pelvis_in_imu_ * interpolate(a.lidar_in_pelvis, b.lidar_in_pelvis, f);
}

void LioEstimator::propagate_to(NavState& s, double t_s, std::vector<PoseAt>* trace, bool with_cov) const {
  if (imu_.empty()) return;
  const auto record = [&] {
    if (!trace) return;
    const Eigen::Isometry3d l = lidar_in_imu_at(s, s.t_s);
    trace->push_back({s.t_s, s.rot * l.linear(), s.rot * l.translation() + s.pos});
  };
  record();
  while (s.t_s < t_s) {
    // advance the cursor to the last sample at or before the state's time
    while (s.cursor + 1 < imu_.size() && imu_[s.cursor + 1].t_s <= s.t_s) ++s.cursor;
    const ImuSample& a = imu_[s.cursor];
    if (s.cursor + 1 >= imu_.size()) {  // nothing newer: hold the last reading
      step(s, a, a, t_s - s.t_s, with_cov);
      s.t_s = t_s;
      record();
      break;
    }
    const ImuSample& b = imu_[s.cursor + 1];
    const double t_next = std::min(b.t_s, t_s);
    step(s, a, b, t_next - s.t_s, with_cov);
    s.t_s = t_next;
    if (t_next >= b.t_s) ++s.cursor;
    record();
  }
  s.rot = orthonormalized(s.rot);
}

void LioEstimator::add_imu(const ImuSample& sample) {
  if (!imu_.empty() && std::isfinite(sample.t_s) && std::fabs(sample.t_s - imu_.back().t_s) > config_.clock_jump_s) {
    // a new clock: nothing measured on the old one applies to it
    ++counters_.clock_jumps;
    imu_.clear();
    scans_.clear();
    scan_ends_.clear();
    reset();
  }
  if (!imu_.empty() && !(sample.t_s > imu_.back().t_s)) {
    ++counters_.imu_out_of_order;
    return;
  }
  if (!std::isfinite(sample.t_s) || !sample.gyro_rad_s.allFinite() || !sample.accel_m_s2.allFinite() ||
      !sample.lidar_in_pelvis.matrix().allFinite()) {
    ++counters_.imu_out_of_order;
    return;
  }
  if (!imu_.empty() && sample.t_s - imu_.back().t_s > config_.max_imu_gap_s) ++counters_.imu_gaps;
  ++counters_.imu_samples;
  imu_.push_back(sample);
  if (status_ == Status::kTracking) {
    propagate_to(head_, sample.t_s, nullptr, true);
    // no scan for a long time: dead-reckon the filter forward so the buffer stays bounded
    if (sample.t_s - filter_.t_s > 2.0) {
      propagate_to(filter_, sample.t_s - 1.0, nullptr, true);
      drop_old_imu();
    }
  } else {
    // while starting, keep what the average and a queued scan can need
    const double keep_s = config_.init_duration_s + 2.0;
    while (imu_.size() > 2 && imu_.front().t_s < sample.t_s - keep_s) imu_.pop_front();
  }
}

void LioEstimator::drop_old_imu() {
  // keep the sample at or before the filter's time: the next interval starts from it
  const std::size_t n = std::min(filter_.cursor, head_.cursor);
  for (std::size_t i = 0; i < n; ++i) imu_.pop_front();
  filter_.cursor -= n;
  head_.cursor -= n;
}

void LioEstimator::refresh_head() {
  head_ = filter_;
  if (!imu_.empty()) propagate_to(head_, imu_.back().t_s, nullptr, true);
}

// ---------------------------------------------------------------------------------------------
// scans

void LioEstimator::add_scan(LidarScan scan) {
  ++counters_.scans_received;
  if (!imu_.empty() && scan.stamp_s > imu_.back().t_s + config_.clock_jump_s) {
    ++counters_.scans_skipped;  // stamped on the clock before a jump back: no IMU sample would ever cover it
    return;
  }
  float last = 0;
  for (const auto& p : scan.points) last = std::max(last, p.offset_time_s);
  scan_ends_.push_back(scan.stamp_s + last);
  scans_.push_back(std::move(scan));
  // the IMU stopped: a bounded queue, oldest dropped
  while (scans_.size() > 20) {
    scans_.pop_front();
    scan_ends_.pop_front();
    ++counters_.scans_skipped;
  }
}

std::vector<PelvisState> LioEstimator::process() {
  std::vector<PelvisState> out;
  while (!scans_.empty()) {
    const double t_end = scan_ends_.front();
    if (imu_.empty() || imu_.back().t_s < t_end) break;  // wait for the IMU to cover the scan
    LidarScan scan = std::move(scans_.front());
    scans_.pop_front();
    scan_ends_.pop_front();
    if (status_ == Status::kInitializing) {
      if (!initialize(scan, t_end)) {
        ++counters_.scans_skipped;
        continue;
      }
    } else {
      if (t_end <= filter_.t_s || scan.stamp_s < filter_.t_s - 0.5) {
        ++counters_.scans_skipped;
        continue;
      }
      register_scan(scan, t_end);
      if (!finite(filter_)) {
        ++counters_.resets;
        reset();
        continue;
      }
    }
    out.push_back(pelvis_state(filter_, false));
    drop_old_imu();
    refresh_head();
  }
  return out;
}

std::optional<PelvisState> LioEstimator::latest() const {
  if (status_ != Status::kTracking) return std::nullopt;
  return pelvis_state(head_, true);
}

bool LioEstimator::finite(const NavState& s) const {
  return s.rot.allFinite() && s.pos.allFinite() && s.vel.allFinite() && s.bg.allFinite() && s.ba.allFinite() &&
         s.cov.allFinite();
}

PelvisState LioEstimator::pelvis_state(const NavState& s, bool propagated) const {
  PelvisState out;
  out.t_s = s.t_s;
  out.imu_propagated = propagated;
  const Matrix3d r_wp = s.rot * pelvis_in_imu_.linear();
  const Vector3d t_ip = pelvis_in_imu_.translation();  // the pelvis origin in the IMU frame
  const Vector3d gyro = imu_.empty() ? Vector3d::Zero() : imu_[std::min(s.cursor, imu_.size() - 1)].gyro_rad_s;
  const Vector3d w_i = gyro - s.bg;
  out.position_w = s.pos + s.rot * t_ip;
  out.quat_w = Eigen::Quaterniond(r_wp).normalized();
  out.lin_vel_w = s.vel + s.rot * w_i.cross(t_ip);
  const Matrix3d r_pi = config_.imu_in_pelvis.linear();
  out.ang_vel_b = r_pi * w_i;
  // first order: d(p + R t) = dp - R [t]x dtheta; the rotation error turned into the pelvis frame
  Eigen::Matrix<double, 6, kDim> j = Eigen::Matrix<double, 6, kDim>::Zero();
  j.block<3, 3>(0, 0) = -s.rot * skew(t_ip);
  j.block<3, 3>(0, 3) = Matrix3d::Identity();
  j.block<3, 3>(3, 0) = r_pi;
  out.pose_cov = j * s.cov * j.transpose();
  out.twist_cov.block<3, 3>(0, 0) = s.cov.block<3, 3>(6, 6);
  out.twist_cov.block<3, 3>(3, 3) = r_pi * s.cov.block<3, 3>(9, 9) * r_pi.transpose();
  out.gyro_bias_rad_s = s.bg;
  out.accel_bias_m_s2 = s.ba;
  return out;
}

// ---------------------------------------------------------------------------------------------
// the start: gravity from the IMU at rest, the floor from the first scan

bool LioEstimator::initialize(const LidarScan& scan, double t_end) {
  if (imu_.empty() || t_end - imu_.front().t_s < config_.init_duration_s) return false;
  // the IMU averaged over the window before the scan's end
  Vector3d acc = Vector3d::Zero(), gyro = Vector3d::Zero();
  int n = 0;
  for (const auto& s : imu_) {
    if (s.t_s < t_end - config_.init_duration_s || s.t_s > t_end) continue;
    acc += s.accel_m_s2;
    gyro += s.gyro_rad_s;
    ++n;
  }
  if (n < 10) return false;
  acc /= n;
  gyro /= n;
  double acc_var = 0;
  for (const auto& s : imu_) {
    if (s.t_s < t_end - config_.init_duration_s || s.t_s > t_end) continue;
    acc_var += (s.accel_m_s2 - acc).squaredNorm();
  }
  const bool still =
      gyro.norm() < config_.init_max_gyro_rad_s && std::sqrt(acc_var / n) < config_.init_max_accel_std_m_s2;
  if (!still && config_.init_require_still) return false;

  // roll and pitch of the pelvis from the specific force (it points up at rest), yaw zero
  const Matrix3d r_pi = config_.imu_in_pelvis.linear();
  const Vector3d a_p = r_pi * acc;
  const double roll = std::atan2(a_p.y(), a_p.z());
  const double pitch = std::atan2(-a_p.x(), std::hypot(a_p.y(), a_p.z()));
  Matrix3d r_wp = (Eigen::AngleAxisd(pitch, Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Vector3d::UnitX()))
                      .toRotationMatrix();

  NavState s;
  s.t_s = t_end;
  s.cursor = 0;
  while (s.cursor + 1 < imu_.size() && imu_[s.cursor + 1].t_s <= t_end) ++s.cursor;
  s.bg = still ? gyro : Vector3d::Zero();
  const Vector3d t_pi = config_.imu_in_pelvis.translation();
  const auto set_pose = [&](const Matrix3d& rot_wp, double height) {
    s.rot = rot_wp * r_pi;
    s.pos = Vector3d(0, 0, height) + rot_wp * t_pi;
  };
  set_pose(r_wp, 0.0);

  // the first scan, at rest: each point with the LiDAR's pose at its time (the waist may move)
  downsample(scan);
  std::vector<PoseAt> trace;
  {
    NavState at = s;
    at.cursor = 0;
    while (at.cursor + 1 < imu_.size() && imu_[at.cursor + 1].t_s <= scan.stamp_s) ++at.cursor;
    for (std::size_t i = at.cursor; i < imu_.size(); ++i) {
      const double t = std::clamp(imu_[i].t_s, scan.stamp_s, t_end);
      at.cursor = i;
      const Eigen::Isometry3d l = lidar_in_imu_at(at, t);
      trace.push_back({t, s.rot * l.linear(), s.rot * l.translation() + s.pos});
      if (imu_[i].t_s >= t_end) break;
    }
  }
  deskew(trace, s);
  if (body_.size() < 20) return false;

  // the floor: the lowest points of the gravity-aligned scan, a plane through them
  const auto world_z = [&](std::vector<Vector3d>& w) {
    w.resize(body_.size());
    for (std::size_t i = 0; i < body_.size(); ++i) w[i] = s.rot * body_[i] + s.pos;
    std::sort(w.begin(), w.end(), [](const Vector3d& a, const Vector3d& b) { return a.z() < b.z(); });
  };
  std::vector<Vector3d> w;
  world_z(w);
  const auto lowest = static_cast<std::size_t>(std::max(10.0, config_.floor_fraction * static_cast<double>(w.size())));
  std::vector<Vector3d> floor(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(std::min(lowest, w.size())));
  double height = 0;
  bool fitted = false;
  {
    std::vector<Vector3d> inliers = floor;
    PlaneFit fit{};
    for (int round = 0; round < 4 && inliers.size() >= 10; ++round) {
      fit = fit_plane(inliers, static_cast<int>(inliers.size()));
      double rms = 0;
      for (const auto& p : inliers) rms += std::pow(fit.normal.dot(p) + fit.offset, 2);
      rms = std::sqrt(rms / static_cast<double>(inliers.size()));
      const double gate = std::max(0.03, 2.5 * rms);
      std::vector<Vector3d> next;
      for (const auto& p : floor) {
        if (std::abs(fit.normal.dot(p) + fit.offset) < gate) next.push_back(p);
      }
      inliers.swap(next);
    }
    if (inliers.size() >= 10) {
      fit = fit_plane(inliers, static_cast<int>(inliers.size()));
      if (fit.normal.z() < 0) {
        fit.normal = -fit.normal;
        fit.offset = -fit.offset;
      }
      fitted = fit.normal.z() > std::cos(10.0 * 3.14159265358979 / 180);
    }
    if (fitted) {
      if (config_.level_floor) {
        // the floor defines level: turn its normal onto z, keep the yaw at zero
        const Matrix3d level = Eigen::Quaterniond::FromTwoVectors(fit.normal, Vector3d::UnitZ()).toRotationMatrix();
        r_wp = without_yaw(level * r_wp);
        set_pose(r_wp, 0.0);
        double z = 0;
        for (const auto& p : inliers) z += (level * p).z();
        height = -z / static_cast<double>(inliers.size());
      } else {
        height = fit.offset / fit.normal.z();  // minus the plane's z below the pelvis (x = y = 0)
      }
    }
  }
  if (!fitted) {
    ++counters_.floor_fit_failed;
    double z = 0;
    for (const auto& p : floor) z += p.z();
    height = -z / static_cast<double>(floor.size());
  }
  set_pose(r_wp, height);
  start_height_m_ = height;
  // at rest the specific force is gravity alone: what remains is the accelerometer's bias
  s.ba = still ? Vector3d(acc - s.rot.transpose() * Vector3d(0, 0, config_.gravity_m_s2)) : Vector3d::Zero();
  s.vel.setZero();
  s.cov.setZero();
  const auto sq = [](double v) { return v * v; };
  const double tilt_sigma = fitted && config_.level_floor ? 0.002 : 0.01;
  s.cov.block<3, 3>(0, 0).diagonal() << sq(tilt_sigma), sq(tilt_sigma), sq(1e-4);  // yaw defines the frame
  s.cov.block<3, 3>(3, 3).diagonal().setConstant(sq(1e-3));
  s.cov.block<3, 3>(6, 6).diagonal().setConstant(sq(still ? 0.01 : 0.3));
  s.cov.block<3, 3>(9, 9).diagonal().setConstant(sq(still ? 2e-3 : 0.02));
  s.cov.block<3, 3>(12, 12).diagonal().setConstant(sq(still ? 0.03 : 0.2));
  if (!finite(s)) return false;

  map_.clear();
  insert_scan(s);
  last_trim_pos_ = s.pos;
  filter_ = s;
  status_ = Status::kTracking;
  counters_.last_points = static_cast<int>(scan.points.size());
  counters_.last_downsampled = static_cast<int>(body_.size());
  counters_.last_matched = 0;
  counters_.last_iterations = 0;
  ++counters_.scans_registered;
  return true;
}

// ---------------------------------------------------------------------------------------------
// registration

void LioEstimator::downsample(const LidarScan& scan) {
  // one point per voxel of the LiDAR frame (the one nearest the voxel's centre): sort by voxel
  const double inv = 1.0 / config_.scan_voxel_m;
  const double min2 = config_.min_range_m * config_.min_range_m, max2 = config_.max_range_m * config_.max_range_m;
  keys_.clear();
  int in_range = 0;
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    const ScanPoint& p = scan.points[i];
    const double r2 = double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z;
    if (!(r2 >= min2 && r2 <= max2) || !std::isfinite(p.offset_time_s)) continue;
    ++in_range;
    // 12 bits per axis (validate() keeps max_range / voxel below 2000), 24 bits of index
    const auto index = [&](float v) { return static_cast<std::uint64_t>(std::floor(v * inv) + 2048) & 0xfff; };
    const std::uint64_t key = (index(p.x) << 48) | (index(p.y) << 36) | (index(p.z) << 24);
    keys_.push_back(key | (static_cast<std::uint64_t>(i) & 0xffffff));
  }
  // sorted by voxel, each voxel's points in index order: what std::sort of the whole keys gives,
  // by three stable counting passes over the 36 voxel bits (a fifth of std::sort's time at 20k points)
  keys_tmp_.resize(keys_.size());
  for (int shift = 24; shift < 60; shift += 12) {
    std::array<std::uint32_t, 4097> start{};
    for (const std::uint64_t key : keys_) ++start[((key >> shift) & 0xfff) + 1];
    for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
    for (const std::uint64_t key : keys_) keys_tmp_[start[(key >> shift) & 0xfff]++] = key;
    keys_.swap(keys_tmp_);
  }
  kept_.clear();
  const std::uint64_t voxel_mask = ~std::uint64_t{0xffffff};
  for (std::size_t a = 0; a < keys_.size();) {
    std::size_t b = a;
    int best = -1;
    double best_d2 = 1e300;
    const std::uint64_t voxel = keys_[a] & voxel_mask;
    for (; b < keys_.size() && (keys_[b] & voxel_mask) == voxel; ++b) {
      const int i = static_cast<int>(keys_[b] & 0xffffff);
      const ScanPoint& p = scan.points[static_cast<std::size_t>(i)];
      const auto off = [&](float v) {
        const double u = v * inv;
        return u - std::floor(u) - 0.5;
      };
      const double d2 = off(p.x) * off(p.x) + off(p.y) * off(p.y) + off(p.z) * off(p.z);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = i;
      }
    }
    kept_.push_back(best);
    a = b;
  }
  // an even subset when still too many
  const auto cap = static_cast<std::size_t>(config_.max_scan_points);
  if (kept_.size() > cap) {
    std::vector<int> subset(cap);
    for (std::size_t k = 0; k < cap; ++k) subset[k] = kept_[k * kept_.size() / cap];
    kept_.swap(subset);
  }
  counters_.last_points = in_range;
  // deskew() reads the kept points from this scan
  range_.resize(kept_.size());
  body_.resize(kept_.size());
  for (std::size_t k = 0; k < kept_.size(); ++k) {
    const ScanPoint& p = scan.points[static_cast<std::size_t>(kept_[k])];
    body_[k] = Vector3d(p.x, p.y, p.z);  // LiDAR frame until deskew()
    range_[k] = static_cast<float>(body_[k].norm());
  }
  point_t_.resize(kept_.size());
  for (std::size_t k = 0; k < kept_.size(); ++k) {
    point_t_[k] = scan.stamp_s + (config_.deskew ? scan.points[static_cast<std::size_t>(kept_[k])].offset_time_s : 0.0f);
  }
}

void LioEstimator::deskew(const std::vector<PoseAt>& trace, const NavState& end) {
  // each point: LiDAR frame at its time -> world (the propagated pose then) -> IMU frame at the end
  const Matrix3d r_end_t = end.rot.transpose();
  std::vector<Eigen::Matrix<double, 3, 4>> rel(trace.size());
  std::vector<double> times(trace.size());
  for (std::size_t j = 0; j < trace.size(); ++j) {
    rel[j].leftCols<3>() = r_end_t * trace[j].rot;
    rel[j].col(3) = r_end_t * (trace[j].pos - end.pos);
    times[j] = trace[j].t_s;
  }
  for (std::size_t k = 0; k < body_.size(); ++k) {
    const double t = point_t_[k];
    const Vector3d p = body_[k];
    if (trace.empty()) continue;
    // 5 ms between poses: a linear blend of the two transforms is exact to well under a millimetre
    const auto it = std::upper_bound(times.begin(), times.end(), t);
    Eigen::Matrix<double, 3, 4> m;
    if (it == times.begin()) {
      m = rel.front();
    } else if (it == times.end()) {
      m = rel.back();
    } else {
      const auto j = static_cast<std::size_t>(it - times.begin());
      const double span = times[j] - times[j - 1];
      const double f = span > 0 ? (t - times[j - 1]) / span : 1.0;
      m = (1 - f) * rel[j - 1] + f * rel[j];
    }
    body_[k] = m.leftCols<3>() * p + m.col(3);
  }
}

bool LioEstimator::imu_still(const NavState& from, double t_end) const {
  if (config_.zero_velocity_sigma_m_s <= 0) return false;
  int n = 0;
  for (std::size_t i = from.cursor; i < imu_.size() && imu_[i].t_s <= t_end + 0.01; ++i) {
    const ImuSample& m = imu_[i];
    if ((m.gyro_rad_s - from.bg).norm() > config_.still_max_gyro_rad_s) return false;
    if (std::abs((m.accel_m_s2 - from.ba).norm() - config_.gravity_m_s2) > config_.still_max_accel_dev_m_s2) return false;
    ++n;
  }
  return n >= 3;
}

int LioEstimator::update(NavState& s, bool still) {
  const NavState prior = s;
  const Cov prior_info = prior.cov.ldlt().solve(Cov::Identity());
  const double inv_var = 1.0 / (config_.point_sigma_m * config_.point_sigma_m);
  const double inv_zv = still ? 1.0 / (config_.zero_velocity_sigma_m_s * config_.zero_velocity_sigma_m_s) : 0.0;
  const float max_nd = static_cast<float>(config_.max_neighbour_distance_m);
  const int k = config_.neighbours;
  planes_.assign(body_.size(), Plane{Vector3d::Zero(), 0.0, false});
  Eigen::Vector3f nn[VoxelMap::kMaxK];
  float nn_d2[VoxelMap::kMaxK];
  Matrix3d searched_rot = s.rot;
  Vector3d searched_pos = s.pos;
  Cov info = prior_info;
  int matched = 0;
  int iterations = 0;
  double search_ms = 0;
  const auto t_update = StageClock::now();
  for (int it = 0; it < config_.max_iterations; ++it) {
    ++iterations;
    // new correspondences when the pose moved since the last search (always at the start)
    const bool search = it == 0 || (s.pos - searched_pos).norm() > 0.01 ||
                        so3_log(searched_rot.transpose() * s.rot).norm() > 0.005;
    if (search) {
      searched_rot = s.rot;
      searched_pos = s.pos;
    }
    // correspondences: a plane through the k nearest map points of each point
    if (search) {
      const auto t0 = StageClock::now();
      for (std::size_t i = 0; i < body_.size(); ++i) {
        const Vector3d p_w = s.rot * body_[i] + s.pos;
        Plane& plane = planes_[i];
        plane.valid = false;
        const int found = map_.nearest(p_w.cast<float>(), k, max_nd, nn, nn_d2);
        if (found == k) {
          const PlaneFit fit = fit_plane(nn, k);
          if (fit.max_residual <= config_.plane_max_residual_m) plane = {fit.normal, fit.offset, true};
        }
      }
      search_ms += ms_between(t0, StageClock::now());
    }
    Eigen::Matrix<double, 6, 6> hth = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> htz = Eigen::Matrix<double, 6, 1>::Zero();
    matched = 0;
    const Matrix3d rt = s.rot.transpose();
    for (std::size_t i = 0; i < body_.size(); ++i) {
      const Plane& plane = planes_[i];
      if (!plane.valid) continue;
      const Vector3d p_w = s.rot * body_[i] + s.pos;
      const double z = plane.normal.dot(p_w) + plane.offset;
      // FAST-LIO's gate: farther points may sit farther from their plane
      if (std::abs(z) > 0.111 * std::sqrt(std::max(range_[i], 1e-3f))) continue;
      // Huber weight: a residual beyond 3 sigma counts linearly
      const double c = 3 * config_.point_sigma_m;
      const double w = std::abs(z) <= c ? 1.0 : c / std::abs(z);
      Eigen::Matrix<double, 6, 1> h;
      h.head<3>() = body_[i].cross(rt * plane.normal);
      h.tail<3>() = plane.normal;
      hth.noalias() += w * h * h.transpose();
      htz.noalias() += w * h * z;
      ++matched;
    }
    const bool lidar = matched >= config_.min_matches;
    if (!lidar && !still) break;
    // the iterated update: prior term about the propagated state, point-to-plane terms here
    Eigen::Matrix<double, kDim, 1> dx;
    dx.segment<3>(0) = so3_log(prior.rot.transpose() * s.rot);
    dx.segment<3>(3) = s.pos - prior.pos;
    dx.segment<3>(6) = s.vel - prior.vel;
    dx.segment<3>(9) = s.bg - prior.bg;
    dx.segment<3>(12) = s.ba - prior.ba;
    info = prior_info;
    Eigen::Matrix<double, kDim, 1> rhs = -prior_info * dx;
    if (lidar) {
      info.topLeftCorner<6, 6>() += inv_var * hth;
      rhs.head<6>() -= inv_var * htz;
    }
    if (still) {  // the velocity measured as zero
      info.block<3, 3>(6, 6).diagonal().array() += inv_zv;
      rhs.segment<3>(6) -= inv_zv * s.vel;
    }
    const Eigen::Matrix<double, kDim, 1> delta = info.ldlt().solve(rhs);
    s.rot = orthonormalized(s.rot * so3_exp(delta.segment<3>(0)));
    s.pos += delta.segment<3>(3);
    s.vel += delta.segment<3>(6);
    s.bg += delta.segment<3>(9);
    s.ba += delta.segment<3>(12);
    if (delta.segment<3>(0).norm() < 1e-4 && delta.segment<3>(3).norm() < 1e-4) break;
  }
  counters_.last_iterations = iterations;
  counters_.last_stage_ms.correspondences_ms = search_ms;
  counters_.last_stage_ms.update_ms = ms_between(t_update, StageClock::now()) - search_ms;
  if (matched < config_.min_matches && !still) {
    s = prior;
    return matched;
  }
  if (still) ++counters_.zero_velocity_updates;
  s.cov = info.ldlt().solve(Cov::Identity());
  s.cov = 0.5 * (s.cov + s.cov.transpose());
  return matched;
}

void LioEstimator::insert_scan(const NavState& s) {
  for (const auto& p : body_) map_.insert((s.rot * p + s.pos).cast<float>());
}

void LioEstimator::register_scan(const LidarScan& scan, double t_end) {
  auto& stage = counters_.last_stage_ms;
  const auto t0 = StageClock::now();
  downsample(scan);
  const auto t1 = StageClock::now();
  NavState s = filter_;
  std::vector<PoseAt> trace;
  trace.reserve(64);
  const bool still = imu_still(filter_, t_end);
  propagate_to(s, t_end, &trace, true);
  const auto t2 = StageClock::now();
  deskew(trace, s);
  const auto t3 = StageClock::now();
  stage.downsample_ms = ms_between(t0, t1);
  stage.propagate_ms = ms_between(t1, t2);
  stage.deskew_ms = ms_between(t2, t3);
  const int matched = update(s, still);  // sets the correspondences and update stages
  counters_.last_downsampled = static_cast<int>(body_.size());
  counters_.last_matched = matched;
  if (matched >= config_.min_matches) {
    ++counters_.scans_registered;
  } else {
    ++counters_.scans_unmatched;
  }
  // the map grows with every scan, matched or not (a new area has nothing to match yet)
  const auto t4 = StageClock::now();
  insert_scan(s);
  if ((s.pos - last_trim_pos_).norm() > 1.0) {
    map_.trim(s.pos);
    last_trim_pos_ = s.pos;
  }
  stage.map_ms = ms_between(t4, StageClock::now());
  filter_ = s;
}

}  // namespace scenebot::odometry
