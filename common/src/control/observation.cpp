#include "scenebot/control/observation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace scenebot::control {
namespace {

std::size_t index_of(Segment s) { return static_cast<std::size_t>(s); }

Eigen::Quaterniond quat_of(const std::array<float, 4>& wxyz) {
  return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized();
}

// Writes values at out[k...], advancing k.
struct Writer {
  std::span<float> out;
  std::size_t k = 0;
  void put(double v) { out[k++] = static_cast<float>(v); }
  template <class Range>
  void put_all(const Range& r) {
    for (const auto& v : r) put(v);
  }
};

}  // namespace

Layout::Layout(const Ablation& ablation, int version) : version_(version) {
  if (version < kOldestVersion || version > kVersion) {
    throw std::invalid_argument("observation layout version " + std::to_string(version) + ": this build knows " +
                                std::to_string(kOldestVersion) + " to " + std::to_string(kVersion));
  }
  for (std::size_t i = 0; i < kSegments.size(); ++i) {
    const Segment s = kSegments[i].segment;
    present_[i] = !(ablation.local && s == Segment::kRootState) && !(version < 3 && s == Segment::kArmCommand);
    offset_[i] = dim_;
    if (present_[i]) dim_ += kSegments[i].size;
  }
}

bool Layout::has(Segment s) const { return present_[index_of(s)]; }
std::size_t Layout::size(Segment s) const { return has(s) ? kSegments[index_of(s)].size : 0; }
std::size_t Layout::offset(Segment s) const {
  if (!has(s)) throw std::out_of_range(std::string(kSegments[index_of(s)].name) + " is not in this layout");
  return offset_[index_of(s)];
}

Eigen::Quaterniond heading(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q.normalized() * Eigen::Vector3d::UnitX();
  return Eigen::Quaterniond(Eigen::AngleAxisd(std::atan2(x.y(), x.x()), Eigen::Vector3d::UnitZ()));
}

std::array<double, 6> rotation_6d(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  return {r(0, 0), r(1, 0), r(2, 0), r(0, 1), r(1, 1), r(2, 1)};
}

void zero_ablated_labels(const Layout& layout, const Ablation& ablation, std::span<float> obs) {
  if (obs.size() % layout.dim() != 0) {
    throw std::invalid_argument("observations: " + std::to_string(obs.size()) +
                                " values are not whole observations of " + std::to_string(layout.dim()));
  }
  const std::size_t labels = layout.offset(Segment::kContactLabels);
  for (std::size_t start = 0; start < obs.size(); start += layout.dim()) {
    for (std::size_t i = 0; i < kNumLabels; ++i) {
      if (label_zeroed(ablation, i)) obs[start + labels + i] = 0.0f;
    }
  }
}

bool build_observation(const Layout& layout, const Ablation& ablation, const RobotState& s,
                       const msg::ReferenceFrame& ref, std::span<const float> previous_action, std::span<float> out) {
  namespace g1 = robot::g1;
  if (out.size() != layout.dim() || previous_action.size() != g1::kNumJoints) return false;
  const Eigen::Quaterniond root = s.root_quat_w.normalized();
  const Eigen::Quaterniond ref_root = quat_of(ref.root_quat_wxyz);
  Writer w{out};

  // command
  for (std::size_t j = 0; j < kNumLowerBody; ++j) w.put(ref.joint_pos[j]);
  for (std::size_t j = 0; j < kNumLowerBody; ++j) w.put(ref.joint_vel[j]);
  for (const msg::Pose* pose : {&ref.head_b, &ref.left_wrist_b, &ref.right_wrist_b}) {
    w.put_all(pose->position);
    w.put_all(rotation_6d(quat_of(pose->quat_wxyz)));
  }
  if (layout.has(Segment::kArmCommand)) {
    for (std::size_t j = kNumLowerBody; j < g1::kNumJoints; ++j) w.put(ref.joint_pos[j]);
    for (std::size_t j = kNumLowerBody; j < g1::kNumJoints; ++j) w.put(ref.joint_vel[j]);
  }

  // contact labels
  for (std::size_t i = 0; i < kNumLabels; ++i)
    w.put(label_zeroed(ablation, i) ? 0.0 : (ref.contact_labels[i] ? 1.0 : 0.0));

  // proprioception
  for (std::size_t j = 0; j < g1::kNumJoints; ++j)
    w.put(s.q[static_cast<Eigen::Index>(j)] - g1::kJoints[j].default_rad);
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) w.put(s.dq[static_cast<Eigen::Index>(j)]);
  w.put_all(root.conjugate() * Eigen::Vector3d(0, 0, -1));
  w.put_all(s.root_ang_vel_b);

  // root state: relative to the reference only
  if (layout.has(Segment::kRootState)) {
    const Eigen::Vector3d ref_pos(ref.root_pos_w[0], ref.root_pos_w[1], ref.root_pos_w[2]);
    w.put_all(heading(root).conjugate() * (ref_pos - s.root_pos_w));
    w.put_all(rotation_6d(root.conjugate() * ref_root));
    w.put_all(root.conjugate() * s.root_lin_vel_w);
  }

  // previous action
  for (float a : previous_action) w.put(a);

  if (w.k != out.size()) throw std::logic_error("observation table and builder disagree");
  for (float v : out) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace scenebot::control
