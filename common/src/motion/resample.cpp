#include "scenebot/motion/resample.hpp"

#include <cmath>
#include <stdexcept>

namespace scenebot::motion {
namespace {

// Output frame count and, per output frame, the input frame below it and the blend factor.
struct Timeline {
  int frames = 0;
  double in_fps = 0, out_fps = 0;
  void at(int k, int n_in, int& i0, double& a) const {
    const double t = k / out_fps * in_fps;
    i0 = std::min(static_cast<int>(std::floor(t)), n_in - 1);
    a = std::clamp(t - i0, 0.0, 1.0);
    if (i0 == n_in - 1) a = 0.0;
  }
};

Timeline timeline(int n_in, double in_fps, double out_fps) {
  if (!(out_fps > 0) || !std::isfinite(out_fps)) throw std::invalid_argument("resample: fps must be positive");
  if (!(in_fps > 0)) throw std::invalid_argument("resample: the input has no valid fps");
  Timeline t;
  t.in_fps = in_fps;
  t.out_fps = out_fps;
  const double duration = n_in > 1 ? (n_in - 1) / in_fps : 0.0;
  t.frames = n_in == 0 ? 0 : static_cast<int>(std::floor(duration * out_fps + 1e-9)) + 1;
  return t;
}

Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double t) {
  return a.slerp(t, b).normalized();  // Eigen takes the shorter arc
}

}  // namespace

RobotMotion resample(const RobotMotion& m, double fps) {
  const Timeline tl = timeline(m.num_frames(), m.fps, fps);
  RobotMotion out;
  out.fps = fps;
  out.root_pos_w.resize(static_cast<std::size_t>(tl.frames));
  out.root_quat_w.resize(static_cast<std::size_t>(tl.frames));
  out.joint_pos.resize(static_cast<std::size_t>(tl.frames));
  for (int k = 0; k < tl.frames; ++k) {
    int i0 = 0;
    double a = 0;
    tl.at(k, m.num_frames(), i0, a);
    const auto lo = static_cast<std::size_t>(i0), hi = static_cast<std::size_t>(std::min(i0 + 1, m.num_frames() - 1));
    const auto kk = static_cast<std::size_t>(k);
    out.root_pos_w[kk] = (1 - a) * m.root_pos_w[lo] + a * m.root_pos_w[hi];
    out.root_quat_w[kk] = slerp(m.root_quat_w[lo], m.root_quat_w[hi], a);
    out.joint_pos[kk] = (1 - a) * m.joint_pos[lo] + a * m.joint_pos[hi];
  }
  return out;
}

HumanMotion resample(const HumanMotion& m, double fps) {
  const Timeline tl = timeline(m.num_frames(), m.fps, fps);
  HumanMotion out;
  out.fps = fps;
  out.joint_names = m.joint_names;
  out.parents = m.parents;
  out.positions.resize(static_cast<std::size_t>(tl.frames));
  if (m.has_orientations()) out.orientations.resize(static_cast<std::size_t>(tl.frames));
  for (int k = 0; k < tl.frames; ++k) {
    int i0 = 0;
    double a = 0;
    tl.at(k, m.num_frames(), i0, a);
    const auto lo = static_cast<std::size_t>(i0), hi = static_cast<std::size_t>(std::min(i0 + 1, m.num_frames() - 1));
    const auto kk = static_cast<std::size_t>(k);
    out.positions[kk].resize(m.positions[lo].size());
    for (std::size_t j = 0; j < m.positions[lo].size(); ++j) {
      out.positions[kk][j] = (1 - a) * m.positions[lo][j] + a * m.positions[hi][j];
    }
    if (m.has_orientations()) {
      out.orientations[kk].resize(m.orientations[lo].size());
      for (std::size_t j = 0; j < m.orientations[lo].size(); ++j) {
        out.orientations[kk][j] = slerp(m.orientations[lo][j], m.orientations[hi][j], a);
      }
    }
  }
  return out;
}

}  // namespace scenebot::motion
