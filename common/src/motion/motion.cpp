// Invariants of the in-memory motion types, checked once where data enters (readers, writers).
#include "scenebot/motion/motion.hpp"

#include <array>
#include <cmath>
#include <string_view>
#include <string>

#include "file_io.hpp"

namespace scenebot::motion {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

bool unit(const Eigen::Quaterniond& q) {
  const double n2 = q.squaredNorm();
  return std::isfinite(n2) && std::abs(std::sqrt(n2) - 1.0) <= detail::kUnitQuatTolerance;
}

void check_fps(double fps, const std::string& source) {
  if (!std::isfinite(fps) || fps <= 0.0)
    throw FormatError(source + ": fps " + std::to_string(fps) + " is not positive");
}

}  // namespace

int HumanMotion::index_of(const std::string& name) const {
  for (std::size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void HumanMotion::validate(const std::string& source) const {
  check_fps(fps, source);
  const std::size_t nj = joint_names.size();
  if (nj == 0) throw FormatError(source + ": no joints");
  if (positions.empty()) throw FormatError(source + ": no frames");
  if (!parents.empty()) {
    if (parents.size() != nj) {
      throw FormatError(source + ": " + std::to_string(parents.size()) + " parents for " + std::to_string(nj) +
                        " joints");
    }
    for (std::size_t j = 0; j < nj; ++j) {
      // Parents come first: forward kinematics in joint order is then always valid.
      if (parents[j] < -1 || parents[j] >= static_cast<int>(j)) {
        throw FormatError(source + ": joint " + std::to_string(j) + " (" + joint_names[j] + "): parent " +
                          std::to_string(parents[j]) + " does not precede it");
      }
    }
  }
  if (!orientations.empty() && orientations.size() != positions.size()) {
    throw FormatError(source + ": " + std::to_string(orientations.size()) + " orientation frames for " +
                      std::to_string(positions.size()) + " position frames");
  }
  for (std::size_t f = 0; f < positions.size(); ++f) {
    const std::string where = source + ": frame " + std::to_string(f);
    if (positions[f].size() != nj) {
      throw FormatError(where + ": " + std::to_string(positions[f].size()) + " positions for " + std::to_string(nj) +
                        " joints");
    }
    if (!orientations.empty() && orientations[f].size() != nj) {
      throw FormatError(where + ": " + std::to_string(orientations[f].size()) + " orientations for " +
                        std::to_string(nj) + " joints");
    }
    for (std::size_t j = 0; j < nj; ++j) {
      if (!finite(positions[f][j])) throw FormatError(where + ": joint " + joint_names[j] + ": position not finite");
      if (!orientations.empty() && !unit(orientations[f][j])) {
        throw FormatError(where + ": joint " + joint_names[j] + ": orientation is not a unit quaternion");
      }
    }
  }
}

void RobotMotion::validate(const std::string& source) const {
  check_fps(fps, source);
  const std::size_t n = root_pos_w.size();
  if (n == 0) throw FormatError(source + ": no frames");
  if (root_quat_w.size() != n || joint_pos.size() != n) {
    throw FormatError(source + ": ragged motion: " + std::to_string(n) + " root positions, " +
                      std::to_string(root_quat_w.size()) + " root quaternions, " + std::to_string(joint_pos.size()) +
                      " joint vectors");
  }
  for (std::size_t f = 0; f < n; ++f) {
    const std::string where = source + ": frame " + std::to_string(f);
    if (!finite(root_pos_w[f])) throw FormatError(where + ": root position not finite");
    if (!unit(root_quat_w[f])) {
      throw FormatError(where + ": root quaternion norm " + std::to_string(root_quat_w[f].norm()) + " is not 1");
    }
    if (!joint_pos[f].allFinite()) throw FormatError(where + ": joint angle not finite");
  }
}

}  // namespace scenebot::motion

namespace scenebot::motion {

int mirror_joint(std::size_t joint, double& sign) {
  const std::string_view name = robot::g1::kJoints[joint].name;
  // rotations about x (roll) and z (yaw) change sign in a mirror through the x-z plane; about y (pitch) not
  sign = name.find("roll") != std::string_view::npos || name.find("yaw") != std::string_view::npos ? -1.0 : 1.0;
  std::string partner(name);
  if (name.starts_with("left_")) partner = "right_" + partner.substr(5);
  else if (name.starts_with("right_")) partner = "left_" + partner.substr(6);
  for (std::size_t k = 0; k < robot::g1::kNumJoints; ++k) {
    if (robot::g1::kJoints[k].name == partner) return static_cast<int>(k);
  }
  throw std::logic_error("mirror: no G1 joint named " + partner);
}

RobotMotion mirror(const RobotMotion& m) {
  RobotMotion out;
  out.fps = m.fps;
  std::array<int, robot::g1::kNumJoints> partner{};
  std::array<double, robot::g1::kNumJoints> sign{};
  for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) partner[j] = mirror_joint(j, sign[j]);
  for (int f = 0; f < m.num_frames(); ++f) {
    const auto i = static_cast<std::size_t>(f);
    out.root_pos_w.emplace_back(m.root_pos_w[i].x(), -m.root_pos_w[i].y(), m.root_pos_w[i].z());
    const Eigen::Quaterniond& q = m.root_quat_w[i];
    out.root_quat_w.emplace_back(q.w(), -q.x(), q.y(), -q.z());  // M R M with M = diag(1, -1, 1)
    JointVector qj;
    for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
      qj[static_cast<Eigen::Index>(j)] = sign[j] * m.joint_pos[i][partner[j]];
    }
    out.joint_pos.push_back(qj);
  }
  return out;
}

}  // namespace scenebot::motion
