#include "scenebot/services/state_fusion.hpp"

#include <mrpt/poses/CPose3D.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/poses/CPose3DQuat.h>

#include <cmath>

namespace scenebot::services {
namespace {

constexpr double kGravity = 9.81;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

Eigen::Quaterniond quat(const std::array<float, 4>& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }

/// (yaw, pitch, roll) of a rotation, ZYX, through MRPT's pose type.
void ypr(const Eigen::Quaterniond& q, double& yaw, double& pitch, double& roll) {
  const mrpt::poses::CPose3D p(mrpt::poses::CPose3DQuat(0, 0, 0, mrpt::math::CQuaternionDouble(q.w(), q.x(), q.y(), q.z())));
  p.getYawPitchRoll(yaw, pitch, roll);
}

Eigen::Quaterniond from_ypr(double yaw, double pitch, double roll) {
  mrpt::math::CQuaternionDouble q;
  mrpt::poses::CPose3D(0, 0, 0, yaw, pitch, roll).getAsQuaternion(q);
  return Eigen::Quaterniond(q.r(), q.x(), q.y(), q.z());
}

struct ImuEntry {
  std::uint64_t stamp_ns;
  msg::ImuSample imu;
};

}  // namespace

struct StateFusion::Impl {
  FusionOptions o;
  std::deque<ImuEntry> history;
  // the state at `stamp_ns`
  bool initialised = false;
  std::uint64_t stamp_ns = 0;
  double yaw = 0, bias = 0;
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  double pitch = 0, roll = 0;
  Eigen::Vector3d gyro_b = Eigen::Vector3d::Zero();
  mrpt::poses::CPose3DPDFGaussian last_odometry;
  std::uint64_t clock_jumps = 0, foreign_odometry = 0;

  /// Back to the state before the first sample (counters kept).
  void start_over() {
    history.clear();
    initialised = false;
    stamp_ns = 0;
    yaw = bias = pitch = roll = 0;
    P = Eigen::Matrix2d::Identity();
    p = v = gyro_b = Eigen::Vector3d::Zero();
  }

  /// One IMU step from the current stamp to `e`'s.
  void propagate(const ImuEntry& e) {
    const double dt = e.stamp_ns > stamp_ns ? 1e-9 * static_cast<double>(e.stamp_ns - stamp_ns) : 0.0;
    const Eigen::Quaterniond q_imu = quat(e.imu.quat_wxyz);
    const Eigen::Vector3d w(e.imu.gyro_rad_s[0], e.imu.gyro_rad_s[1], e.imu.gyro_rad_s[2]);
    const Eigen::Vector3d f(e.imu.accel_m_s2[0], e.imu.accel_m_s2[1], e.imu.accel_m_s2[2]);
    double imu_yaw = 0;
    ypr(q_imu, imu_yaw, pitch, roll);
    // the world-frame yaw rate of the body rate, about the fused attitude
    const Eigen::Quaterniond q = from_ypr(yaw, pitch, roll);
    const double yaw_rate = (q * w).z();
    yaw = wrap(yaw + (yaw_rate - bias) * dt);
    Eigen::Matrix2d F;
    F << 1, -dt, 0, 1;
    Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();
    Q(0, 0) = o.gyro_noise_rad_s * o.gyro_noise_rad_s * dt;
    Q(1, 1) = o.bias_walk_rad_s2 * o.bias_walk_rad_s2 * dt;
    P = F * P * F.transpose() + Q;
    const Eigen::Vector3d a = from_ypr(yaw, pitch, roll) * f - Eigen::Vector3d(0, 0, kGravity);
    p += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    gyro_b = w;
    stamp_ns = e.stamp_ns;
  }
};

StateFusion::StateFusion(FusionOptions options) : impl_(std::make_unique<Impl>()) { impl_->o = options; }
StateFusion::~StateFusion() = default;
StateFusion::StateFusion(StateFusion&&) noexcept = default;
StateFusion& StateFusion::operator=(StateFusion&&) noexcept = default;

ImuVerdict StateFusion::add_imu(std::uint64_t stamp_ns, const msg::ImuSample& imu) {
  Impl& s = *impl_;
  ImuVerdict verdict = ImuVerdict::kAccepted;
  if (!s.history.empty()) {
    const std::uint64_t last = s.history.back().stamp_ns;
    const auto jump_ns = static_cast<std::uint64_t>(s.o.clock_jump_s * 1e9);
    // a jump either way: neither freeze on the old clock nor integrate across the gap
    if (stamp_ns + jump_ns < last || stamp_ns > last + jump_ns) {
      ++s.clock_jumps;
      s.start_over();
      verdict = ImuVerdict::kClockJump;
    } else if (stamp_ns <= last) {
      return ImuVerdict::kStale;
    }
  }
  s.history.push_back({stamp_ns, imu});
  while (s.history.size() > 1 && 1e-9 * static_cast<double>(stamp_ns - s.history.front().stamp_ns) > s.o.history_s) s.history.pop_front();
  if (s.initialised) s.propagate(s.history.back());
  return verdict;
}

void StateFusion::add_odometry(const msg::Odometry& odom) {
  Impl& s = *impl_;
  if (odom.imu_propagated) return;
  if (!s.history.empty()) {
    const double ahead_s = 1e-9 * (static_cast<double>(odom.stamp_ns) - static_cast<double>(s.history.back().stamp_ns));
    if (ahead_s > s.o.clock_jump_s || ahead_s < -(s.o.history_s + s.o.clock_jump_s)) {
      ++s.foreign_odometry;  // stamped on the clock before a jump
      return;
    }
  }
  // the pose with its covariance (MRPT orders it x y z yaw pitch roll; ours is x y z rx ry rz)
  const Eigen::Quaterniond q_odo(odom.quat_wxyz[0], odom.quat_wxyz[1], odom.quat_wxyz[2], odom.quat_wxyz[3]);
  double yaw_odo = 0, pitch = 0, roll = 0;
  ypr(q_odo.normalized(), yaw_odo, pitch, roll);
  mrpt::math::CMatrixDouble66 cov;
  cov.setZero();
  for (int i = 0; i < 6; ++i) {
    const int from = i < 3 ? i : 8 - i;  // yaw <- rz, pitch <- ry, roll <- rx
    for (int j = 0; j < 6; ++j) cov(i, j) = odom.pose_cov[static_cast<std::size_t>(6 * from + (j < 3 ? j : 8 - j))];
  }
  s.last_odometry = mrpt::poses::CPose3DPDFGaussian(
      mrpt::poses::CPose3D(odom.position_w[0], odom.position_w[1], odom.position_w[2], yaw_odo, pitch, roll), cov);
  const double yaw_var = cov(3, 3) > 0 ? cov(3, 3) : s.o.default_yaw_sigma_rad * s.o.default_yaw_sigma_rad;

  // rewind: the state at the odometry's stamp, from the IMU samples up to it
  const Eigen::Vector3d p_odo(odom.position_w[0], odom.position_w[1], odom.position_w[2]);
  const Eigen::Vector3d v_odo(odom.lin_vel_w[0], odom.lin_vel_w[1], odom.lin_vel_w[2]);
  if (!s.initialised) {
    s.initialised = true;
    s.yaw = yaw_odo;
    s.P = Eigen::Vector2d(yaw_var, 1e-4).asDiagonal();
  } else {
    // Kalman update of [yaw, bias] with the odometry's yaw (the prediction is at the newest IMU
    // sample, a scan period at most after the stamp: the yaw moves little in between, and the
    // replay below re-integrates from the corrected value)
    double predicted = s.yaw;
    for (auto it = s.history.rbegin(); it != s.history.rend() && it->stamp_ns > odom.stamp_ns; ++it) {
      const Eigen::Vector3d w(it->imu.gyro_rad_s[0], it->imu.gyro_rad_s[1], it->imu.gyro_rad_s[2]);
      const auto next = std::next(it);
      const std::uint64_t before = next == s.history.rend() ? odom.stamp_ns : std::max(next->stamp_ns, odom.stamp_ns);
      predicted -= ((from_ypr(s.yaw, s.pitch, s.roll) * w).z() - s.bias) * 1e-9 * static_cast<double>(it->stamp_ns - before);
    }
    const double innovation = wrap(yaw_odo - predicted);
    const Eigen::RowVector2d H(1, 0);
    const double S = (H * s.P * H.transpose())(0, 0) + yaw_var;
    const Eigen::Vector2d K = s.P * H.transpose() / S;
    s.yaw = wrap(s.yaw + K(0) * innovation);
    s.bias += K(1) * innovation;
    s.P = (Eigen::Matrix2d::Identity() - K * H) * s.P;
  }
  // position and velocity: the odometry's at its stamp, then the IMU samples since
  const double yaw_now = s.yaw;
  s.p = p_odo;
  s.v = v_odo;
  s.stamp_ns = odom.stamp_ns;
  const Eigen::Matrix2d P_now = s.P;
  const double bias_now = s.bias;
  // replay without touching the yaw filter (already at the newest sample)
  for (const ImuEntry& e : s.history) {
    if (e.stamp_ns <= odom.stamp_ns) continue;
    const double dt = 1e-9 * static_cast<double>(e.stamp_ns - s.stamp_ns);
    double imu_yaw = 0;
    ypr(quat(e.imu.quat_wxyz), imu_yaw, s.pitch, s.roll);
    const Eigen::Vector3d f(e.imu.accel_m_s2[0], e.imu.accel_m_s2[1], e.imu.accel_m_s2[2]);
    const Eigen::Vector3d a = from_ypr(yaw_now, s.pitch, s.roll) * f - Eigen::Vector3d(0, 0, kGravity);
    s.p += s.v * dt + 0.5 * a * dt * dt;
    s.v += a * dt;
    s.gyro_b = Eigen::Vector3d(e.imu.gyro_rad_s[0], e.imu.gyro_rad_s[1], e.imu.gyro_rad_s[2]);
    s.stamp_ns = e.stamp_ns;
  }
  s.yaw = yaw_now;
  s.P = P_now;
  s.bias = bias_now;
}

std::optional<msg::RootState> StateFusion::state() const {
  const Impl& s = *impl_;
  if (!s.initialised) return std::nullopt;
  msg::RootState r;
  r.stamp_ns = s.stamp_ns;
  const Eigen::Quaterniond q = from_ypr(s.yaw, s.pitch, s.roll);
  r.quat_wxyz = {q.w(), q.x(), q.y(), q.z()};
  for (int k = 0; k < 3; ++k) {
    r.position_w[static_cast<std::size_t>(k)] = s.p[k];
    r.lin_vel_w[static_cast<std::size_t>(k)] = s.v[k];
    r.ang_vel_b[static_cast<std::size_t>(k)] = s.gyro_b[k];
  }
  return r;
}

double StateFusion::yaw_bias() const { return impl_->bias; }
double StateFusion::yaw_sigma() const { return std::sqrt(impl_->P(0, 0)); }
std::uint64_t StateFusion::clock_jumps() const { return impl_->clock_jumps; }
std::uint64_t StateFusion::foreign_odometry() const { return impl_->foreign_odometry; }

}  // namespace scenebot::services
