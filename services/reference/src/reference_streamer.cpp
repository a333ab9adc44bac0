#include "scenebot/services/reference_streamer.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace scenebot::services {
namespace {

Eigen::Quaterniond quat(const std::array<float, 4>& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }
std::array<float, 4> wxyz(const Eigen::Quaterniond& q) {
  return {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
}
template <std::size_t N>
void lerp(std::array<float, N>& out, const std::array<float, N>& a, const std::array<float, N>& b, double t) {
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<float>(a[i] + t * (b[i] - a[i]));
}
msg::Pose blend_pose(const msg::Pose& a, const msg::Pose& b, double t) {
  msg::Pose p;
  lerp(p.position, a.position, b.position, t);
  p.quat_wxyz = wxyz(quat(a.quat_wxyz).slerp(t, quat(b.quat_wxyz)));
  return p;
}

}  // namespace

void anchor_at_origin(std::vector<msg::ReferenceFrame>& frames) {
  if (frames.empty()) return;
  const Eigen::Quaterniond q0 = quat(frames[0].root_quat_wxyz);
  const Eigen::Vector3d x = q0 * Eigen::Vector3d::UnitX();
  const double yaw = std::atan2(x.y(), x.x());
  const Eigen::Quaterniond undo(Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p0(frames[0].root_pos_w[0], frames[0].root_pos_w[1], 0.0);
  const auto rotate = [&](std::array<float, 3>& v, bool translate) {
    Eigen::Vector3d e(v[0], v[1], v[2]);
    e = undo * (translate ? Eigen::Vector3d(e - p0) : e);
    v = {static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z())};
  };
  for (auto& f : frames) {
    rotate(f.root_pos_w, true);
    rotate(f.root_lin_vel_w, false);
    rotate(f.root_ang_vel_w, false);
    f.root_quat_wxyz = wxyz(undo * quat(f.root_quat_wxyz));
  }
}

msg::ReferenceFrame blend(const msg::ReferenceFrame& a, const msg::ReferenceFrame& b, double t) {
  msg::ReferenceFrame r = b;
  lerp(r.joint_pos, a.joint_pos, b.joint_pos, t);
  lerp(r.joint_vel, a.joint_vel, b.joint_vel, t);
  lerp(r.root_pos_w, a.root_pos_w, b.root_pos_w, t);
  lerp(r.root_lin_vel_w, a.root_lin_vel_w, b.root_lin_vel_w, t);
  lerp(r.root_ang_vel_w, a.root_ang_vel_w, b.root_ang_vel_w, t);
  r.root_quat_wxyz = wxyz(quat(a.root_quat_wxyz).slerp(t, quat(b.root_quat_wxyz)));
  r.head_b = blend_pose(a.head_b, b.head_b, t);
  r.left_wrist_b = blend_pose(a.left_wrist_b, b.left_wrist_b, t);
  r.right_wrist_b = blend_pose(a.right_wrist_b, b.right_wrist_b, t);
  return r;
}

ReferenceStreamer::ReferenceStreamer(std::vector<msg::ReferenceFrame> clip, std::string name, double blend_s)
    : clip_(std::move(clip)), name_(std::move(name)), blend_ticks_(std::max(1, static_cast<int>(std::lround(blend_s * 50.0)))) {
  if (clip_.empty()) throw std::invalid_argument("reference streamer: an empty clip");
}

void ReferenceStreamer::start_blend() {
  if (!started_) return;  // the very first frame needs no blend
  blend_from_ = last_;
  blend_tick_ = 0;
}

bool ReferenceStreamer::command(const msg::ContactCommand& cmd) {
  switch (cmd.mode) {
    case 0:
      labels_ = cmd.contact_labels;
      return true;
    case 1:
      labels_.reset();
      if (external_) {
        external_.reset();
        start_blend();
      }
      return true;
    case 2:
      external_ = cmd.frame;
      start_blend();
      return true;
    default:
      return false;
  }
}

msg::ReferenceFrame ReferenceStreamer::next() {
  msg::ReferenceFrame target;
  if (external_) {
    target = *external_;
  } else {
    const bool at_end = index_ + 1 >= static_cast<int>(clip_.size());
    index_ = std::min(index_ + 1, static_cast<int>(clip_.size()) - 1);
    target = clip_[static_cast<std::size_t>(index_)];
    if (at_end) {  // hold the last frame, still
      target.joint_vel.fill(0.0f);
      target.root_lin_vel_w.fill(0.0f);
      target.root_ang_vel_w.fill(0.0f);
    }
  }
  if (labels_) target.contact_labels = *labels_;
  if (blend_from_) {
    const double t = static_cast<double>(++blend_tick_) / blend_ticks_;
    target = blend(*blend_from_, target, std::min(1.0, t));
    if (blend_tick_ >= blend_ticks_) blend_from_.reset();
  }
  target.clip = external_ ? "command" : name_;
  last_ = target;
  started_ = true;
  return target;
}

}  // namespace scenebot::services
